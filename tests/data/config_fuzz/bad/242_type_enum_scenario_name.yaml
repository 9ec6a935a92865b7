scenario:
  name: 3
