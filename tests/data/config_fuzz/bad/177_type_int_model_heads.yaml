model:
  heads: {}
