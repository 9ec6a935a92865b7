graph:
  max_neighbors: 2.5
