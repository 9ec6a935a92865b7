graph:
  max_neighbors: -99999999999999999999
