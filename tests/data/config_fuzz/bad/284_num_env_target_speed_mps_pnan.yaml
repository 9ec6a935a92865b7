env:
  target_speed_mps: .nan
