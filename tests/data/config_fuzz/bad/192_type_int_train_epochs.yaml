train:
  epochs: 2.5
