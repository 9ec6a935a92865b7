train:
  lr: 1,5
