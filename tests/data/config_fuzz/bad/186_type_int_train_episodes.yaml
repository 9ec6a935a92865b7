train:
  episodes: 2.5
