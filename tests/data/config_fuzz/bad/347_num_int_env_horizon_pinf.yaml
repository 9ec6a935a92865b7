env:
  horizon: .inf
