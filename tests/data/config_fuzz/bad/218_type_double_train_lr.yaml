train:
  lr: {a: 1}
