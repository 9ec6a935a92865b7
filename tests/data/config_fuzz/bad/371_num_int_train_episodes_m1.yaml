train:
  episodes: -1
