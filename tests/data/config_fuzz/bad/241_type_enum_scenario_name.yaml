scenario:
  name: {x: 1}
