graph:
  max_neighbors: ''
