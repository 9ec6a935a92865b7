train:
  lr: .inf
