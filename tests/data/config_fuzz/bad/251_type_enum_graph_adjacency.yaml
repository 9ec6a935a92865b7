graph:
  adjacency: {x: 1}
