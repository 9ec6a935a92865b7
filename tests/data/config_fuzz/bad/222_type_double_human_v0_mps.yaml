human:
  v0_mps: [0.1]
