env:
  horizon: -1
