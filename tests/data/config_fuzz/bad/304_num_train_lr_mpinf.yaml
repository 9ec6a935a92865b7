train:
  lr: -.inf
