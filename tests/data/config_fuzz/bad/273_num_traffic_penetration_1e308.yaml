traffic:
  penetration: 1e308
