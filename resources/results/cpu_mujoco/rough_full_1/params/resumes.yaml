- time: '2026-12-24T13:45:29'
  checkpoint: model_599.pt
  changes:
    agent.max_iterations:
    - 600
    - 800
- time: '2026-12-24T14:02:59'
  checkpoint: model_686.pt
  changes:
    agent.max_iterations:
    - 800
    - 1000
