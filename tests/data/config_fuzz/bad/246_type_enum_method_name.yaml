method:
  name: {x: 1}
