- time: '2026-12-24T14:37:54'
  checkpoint: model_229.pt
  changes:
    agent.max_iterations:
    - 400
    - 600
