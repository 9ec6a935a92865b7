train:
  episodes: [1, 2]
