eval:
  episodes: 12abc
