graph:
  length_scale_m: .inf
