train:
  gamma: abc
