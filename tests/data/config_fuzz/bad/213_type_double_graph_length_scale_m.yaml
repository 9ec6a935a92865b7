graph:
  length_scale_m: 'text'
