traffic:
  vehicles: 12abc
