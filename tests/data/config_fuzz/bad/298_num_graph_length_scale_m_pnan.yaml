graph:
  length_scale_m: .nan
