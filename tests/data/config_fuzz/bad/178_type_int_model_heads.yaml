model:
  heads: true
