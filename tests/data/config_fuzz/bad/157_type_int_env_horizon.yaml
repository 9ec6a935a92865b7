env:
  horizon: 1e3
