train:
  episodes: 2147483648
