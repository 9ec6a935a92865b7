traffic:
  vehicles: .inf
