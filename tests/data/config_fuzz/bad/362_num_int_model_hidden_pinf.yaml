model:
  hidden: .inf
