train:
  epochs: []
