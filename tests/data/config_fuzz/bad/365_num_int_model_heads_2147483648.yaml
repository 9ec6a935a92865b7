model:
  heads: 2147483648
