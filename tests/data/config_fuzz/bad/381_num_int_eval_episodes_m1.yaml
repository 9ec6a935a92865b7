eval:
  episodes: -1
