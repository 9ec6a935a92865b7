eval:
  episodes: 1e3
