traffic:
  penetration: [0.1]
