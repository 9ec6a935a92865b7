human:
  v0_mps: -1e400
