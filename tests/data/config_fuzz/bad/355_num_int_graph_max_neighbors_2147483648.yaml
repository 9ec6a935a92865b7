graph:
  max_neighbors: 2147483648
