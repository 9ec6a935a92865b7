train:
  lr: -1e308
