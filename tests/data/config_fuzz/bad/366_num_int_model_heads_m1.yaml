model:
  heads: -1
