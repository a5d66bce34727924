- time: '2026-12-24T03:43:35'
  checkpoint: model_313.pt
  changes: {}
