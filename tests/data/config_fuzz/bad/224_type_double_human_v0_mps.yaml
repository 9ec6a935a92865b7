human:
  v0_mps: {a: 1}
