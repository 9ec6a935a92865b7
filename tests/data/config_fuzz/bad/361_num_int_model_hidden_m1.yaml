model:
  hidden: -1
