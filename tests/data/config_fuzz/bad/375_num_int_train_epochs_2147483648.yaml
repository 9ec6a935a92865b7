train:
  epochs: 2147483648
