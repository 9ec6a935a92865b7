env:
  horizon: ''
