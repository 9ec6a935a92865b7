env:
  horizon: {}
