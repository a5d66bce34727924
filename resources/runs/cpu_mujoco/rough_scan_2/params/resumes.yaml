- time: '2026-12-25T04:17:37'
  checkpoint: model_562.pt
  changes: {}
- time: '2026-12-25T05:09:50'
  checkpoint: model_799.pt
  changes:
    agent.max_iterations:
    - 800
    - 1600
