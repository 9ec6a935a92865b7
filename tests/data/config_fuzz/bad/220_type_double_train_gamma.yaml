train:
  gamma: [1, 2]
