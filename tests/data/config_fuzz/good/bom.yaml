seed: 8
