model:
  heads: 'text'
