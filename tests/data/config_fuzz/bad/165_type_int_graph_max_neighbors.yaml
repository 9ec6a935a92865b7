graph:
  max_neighbors: true
