graph:
  adjacency: [ring]
