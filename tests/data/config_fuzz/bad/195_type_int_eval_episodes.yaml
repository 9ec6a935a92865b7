eval:
  episodes: 0x
