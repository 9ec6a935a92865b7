graph:
  length_scale_m: 1,5
