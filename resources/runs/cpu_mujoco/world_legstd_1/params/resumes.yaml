- time: '2026-12-24T21:24:06'
  checkpoint: model_599.pt
  changes:
    agent.max_iterations:
    - 600
    - 1300
