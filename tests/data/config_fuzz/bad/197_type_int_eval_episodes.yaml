eval:
  episodes: []
