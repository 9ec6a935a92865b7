graph:
  max_neighbors: .inf
