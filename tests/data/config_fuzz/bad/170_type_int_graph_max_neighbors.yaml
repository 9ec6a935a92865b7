graph:
  max_neighbors: 12abc
