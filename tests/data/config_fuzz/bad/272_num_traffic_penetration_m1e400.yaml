traffic:
  penetration: -1e400
