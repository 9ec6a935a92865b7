model:
  hidden: 1e3
