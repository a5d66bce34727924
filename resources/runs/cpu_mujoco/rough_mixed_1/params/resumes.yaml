- time: '2026-12-25T01:08:44'
  checkpoint: model_265.pt
  changes: {}
- time: '2026-12-25T01:38:25'
  checkpoint: model_486.pt
  changes: {}
