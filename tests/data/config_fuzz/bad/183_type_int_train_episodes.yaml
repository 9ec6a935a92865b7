train:
  episodes: {a: 1}
