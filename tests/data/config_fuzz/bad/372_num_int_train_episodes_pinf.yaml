train:
  episodes: .inf
