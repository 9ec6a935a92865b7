human:
  v0_mps: 'text'
