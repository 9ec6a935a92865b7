eval:
  episodes: 2.5
