model:
  hidden: {a: 1}
