env:
  w_v: .inf
