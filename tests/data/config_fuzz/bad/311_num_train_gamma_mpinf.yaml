train:
  gamma: -.inf
