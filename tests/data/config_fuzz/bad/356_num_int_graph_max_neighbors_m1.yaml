graph:
  max_neighbors: -1
