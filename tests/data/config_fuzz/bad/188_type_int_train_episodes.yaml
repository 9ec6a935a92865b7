train:
  episodes: 12abc
