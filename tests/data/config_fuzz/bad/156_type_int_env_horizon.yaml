env:
  horizon: 2.5
