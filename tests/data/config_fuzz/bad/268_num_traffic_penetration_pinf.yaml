traffic:
  penetration: .inf
