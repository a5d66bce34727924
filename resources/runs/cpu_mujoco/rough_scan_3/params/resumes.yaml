- time: '2026-12-25T07:18:50'
  checkpoint: model_799.pt
  changes:
    agent.max_iterations:
    - 800
    - 1200
