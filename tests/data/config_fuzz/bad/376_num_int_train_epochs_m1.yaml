train:
  epochs: -1
