model:
  hidden: 2.5
