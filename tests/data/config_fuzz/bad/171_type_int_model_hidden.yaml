model:
  hidden: ''
