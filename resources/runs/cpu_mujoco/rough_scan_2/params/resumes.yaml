- time: '2026-12-25T04:17:37'
  checkpoint: model_562.pt
  changes: {}
