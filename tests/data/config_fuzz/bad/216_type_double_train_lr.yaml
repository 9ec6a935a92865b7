train:
  lr: [0.1]
