traffic:
  penetration: .nan
