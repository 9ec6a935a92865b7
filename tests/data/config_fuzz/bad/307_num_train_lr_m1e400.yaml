train:
  lr: -1e400
