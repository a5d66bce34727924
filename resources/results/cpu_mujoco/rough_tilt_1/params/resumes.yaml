- time: '2026-12-24T10:01:20'
  checkpoint: model_436.pt
  changes: {}
- time: '2026-12-24T10:37:42'
  checkpoint: model_541.pt
  changes: {}
