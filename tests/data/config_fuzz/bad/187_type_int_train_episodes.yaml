train:
  episodes: 1e3
