train:
  epochs: ''
