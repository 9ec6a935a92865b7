env:
  w_v: {a: 1}
