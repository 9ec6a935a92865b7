graph:
  length_scale_m: {a: 1}
