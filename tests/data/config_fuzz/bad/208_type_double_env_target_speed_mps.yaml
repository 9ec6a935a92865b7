env:
  target_speed_mps: true
