env:
  w_v: .nan
