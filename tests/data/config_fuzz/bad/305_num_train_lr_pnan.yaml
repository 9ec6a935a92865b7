train:
  lr: .nan
