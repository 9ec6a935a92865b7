graph:
  adjacency: bogus
