env:
  horizon: 2147483648
