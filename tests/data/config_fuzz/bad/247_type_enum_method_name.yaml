method:
  name: 3
