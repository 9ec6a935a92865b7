train:
  epochs: 1.5.3
