train:
  epochs: 12abc
