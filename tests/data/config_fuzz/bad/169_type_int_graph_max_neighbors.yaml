graph:
  max_neighbors: 1e3
