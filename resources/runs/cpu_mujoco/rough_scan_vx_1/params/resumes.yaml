- time: '2026-12-25T08:20:33'
  checkpoint: model_101.pt
  changes:
    agent.max_iterations:
    - 600
    - 500
