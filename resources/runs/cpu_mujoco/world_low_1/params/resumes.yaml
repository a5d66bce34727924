- time: '2026-12-24T16:35:37'
  checkpoint: model_499.pt
  changes:
    agent.max_iterations:
    - 500
    - 1000
