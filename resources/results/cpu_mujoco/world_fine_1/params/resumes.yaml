- time: '2026-12-24T12:55:09'
  checkpoint: model_399.pt
  changes:
    agent.max_iterations:
    - 400
    - 800
