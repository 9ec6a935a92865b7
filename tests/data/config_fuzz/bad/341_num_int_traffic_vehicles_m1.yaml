traffic:
  vehicles: -1
