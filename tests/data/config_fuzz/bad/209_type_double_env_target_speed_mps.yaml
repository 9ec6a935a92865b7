env:
  target_speed_mps: {a: 1}
