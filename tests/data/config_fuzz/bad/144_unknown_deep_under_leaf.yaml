env:
  horizon:
    value: 3
