model:
  heads: 12abc
