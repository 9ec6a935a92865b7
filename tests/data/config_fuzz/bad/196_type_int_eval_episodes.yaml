eval:
  episodes: [1, 2]
