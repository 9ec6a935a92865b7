seed: 1.0
