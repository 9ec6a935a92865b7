train:
  gamma: 1e308
