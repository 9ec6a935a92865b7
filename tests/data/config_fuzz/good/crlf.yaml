seed: 6
env:
  horizon: 80
