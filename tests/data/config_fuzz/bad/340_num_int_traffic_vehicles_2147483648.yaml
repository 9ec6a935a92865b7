traffic:
  vehicles: 2147483648
