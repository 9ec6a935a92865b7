train:
  epochs: 1e3
