graph:
  adjacency: RING
