env:
  w_v: -1e308
