human:
  v0_mps: .nan
