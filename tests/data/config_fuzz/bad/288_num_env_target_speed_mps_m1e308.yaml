env:
  target_speed_mps: -1e308
