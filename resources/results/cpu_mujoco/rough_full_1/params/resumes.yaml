- time: '2026-12-24T13:45:29'
  checkpoint: model_599.pt
  changes:
    agent.max_iterations:
    - 600
    - 800
