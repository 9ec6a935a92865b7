model:
  hidden: 12abc
