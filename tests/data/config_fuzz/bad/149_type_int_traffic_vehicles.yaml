traffic:
  vehicles: 'text'
