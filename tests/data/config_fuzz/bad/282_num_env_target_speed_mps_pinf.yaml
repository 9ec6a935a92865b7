env:
  target_speed_mps: .inf
