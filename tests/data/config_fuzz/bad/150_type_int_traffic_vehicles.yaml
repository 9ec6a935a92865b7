traffic:
  vehicles: 2.5
