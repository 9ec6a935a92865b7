model:
  hidden: 2147483648
