graph:
  max_neighbors: [1, 2]
