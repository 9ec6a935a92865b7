train:
  gamma: .nan
