env:
  target_speed_mps: 1,5
