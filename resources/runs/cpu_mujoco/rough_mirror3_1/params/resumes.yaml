- time: '2026-12-25T13:32:48'
  checkpoint: model_599.pt
  changes:
    agent.max_iterations:
    - 600
    - 800
