graph:
  adjacency: 3
