eval:
  episodes: .inf
