env:
  w_v: [1, 2]
