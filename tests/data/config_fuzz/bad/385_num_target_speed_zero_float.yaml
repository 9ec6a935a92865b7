env: {target_speed_mps: 0.0}
