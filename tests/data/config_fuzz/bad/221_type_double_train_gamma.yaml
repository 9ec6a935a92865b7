train:
  gamma: 'text'
