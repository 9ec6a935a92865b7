train:
  epochs: .inf
