model:
  heads: .inf
