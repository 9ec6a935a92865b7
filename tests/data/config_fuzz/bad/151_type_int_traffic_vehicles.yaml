traffic:
  vehicles: 1e3
