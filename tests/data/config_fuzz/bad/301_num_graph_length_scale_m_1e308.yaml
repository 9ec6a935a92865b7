graph:
  length_scale_m: 1e308
