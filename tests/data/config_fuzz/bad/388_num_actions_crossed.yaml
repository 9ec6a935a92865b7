env: {action_min_mps2: -0.0, action_max_mps2: 0.0}
