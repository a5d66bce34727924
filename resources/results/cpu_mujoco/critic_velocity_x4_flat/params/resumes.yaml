- time: '2026-12-21T03:35:58'
  checkpoint: model_2630.pt
  changes: {}
