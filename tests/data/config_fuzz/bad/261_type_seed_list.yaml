seed: [1]
