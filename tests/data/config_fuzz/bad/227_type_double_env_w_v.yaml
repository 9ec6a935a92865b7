env:
  w_v: abc
