train:
  episodes: 1.5.3
