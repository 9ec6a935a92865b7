model:
  heads: 2.5
