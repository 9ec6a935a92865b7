model:
  hidden: true
