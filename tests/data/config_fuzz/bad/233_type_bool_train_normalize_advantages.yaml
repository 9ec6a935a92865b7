train:
  normalize_advantages: [true]
