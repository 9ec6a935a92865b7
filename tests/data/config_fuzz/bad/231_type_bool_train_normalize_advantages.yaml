train:
  normalize_advantages: 2
