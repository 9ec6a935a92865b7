train:
  gamma: .inf
