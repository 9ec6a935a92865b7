env:
  horizon: [1, 2]
