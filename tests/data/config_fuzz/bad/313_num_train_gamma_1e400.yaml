train:
  gamma: 1e400
