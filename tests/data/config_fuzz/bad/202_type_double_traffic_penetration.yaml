traffic:
  penetration: {a: 1}
