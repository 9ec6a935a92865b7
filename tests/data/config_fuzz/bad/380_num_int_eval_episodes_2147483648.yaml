eval:
  episodes: 2147483648
