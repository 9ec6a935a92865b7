traffic:
  penetration: 'text'
