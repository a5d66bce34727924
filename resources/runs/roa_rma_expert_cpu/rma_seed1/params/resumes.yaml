- time: '2026-12-24T12:18:13'
  checkpoint: model_999.pt
  changes:
    agent.max_iterations:
    - 1000
    - 1100
    agent.algorithm.adaptation_interval:
    - 20
    - 1
