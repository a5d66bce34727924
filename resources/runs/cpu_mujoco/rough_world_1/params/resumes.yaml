- time: '2026-12-24T07:27:16'
  checkpoint: model_599.pt
  changes:
    agent.max_iterations:
    - 600
    - 1500
