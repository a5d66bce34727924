- time: '2026-12-24T16:29:16'
  checkpoint: model_499.pt
  changes:
    agent.max_iterations:
    - 500
    - 1000
