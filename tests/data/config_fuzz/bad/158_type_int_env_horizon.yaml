env:
  horizon: 12abc
