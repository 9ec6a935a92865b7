traffic:
  penetration: -.inf
