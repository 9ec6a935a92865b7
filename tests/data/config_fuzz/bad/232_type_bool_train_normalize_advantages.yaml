train:
  normalize_advantages: maybe
