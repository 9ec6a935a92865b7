model:
  heads: 1e3
