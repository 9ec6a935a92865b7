train:
  normalize_advantages: 'yes please'
