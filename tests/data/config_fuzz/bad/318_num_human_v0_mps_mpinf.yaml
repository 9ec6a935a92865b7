human:
  v0_mps: -.inf
