- time: '2026-12-23T23:20:39'
  checkpoint: model_599.pt
  changes:
    agent.max_iterations:
    - 600
    - 1200
