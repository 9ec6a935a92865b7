graph:
  scan_scale_m: {a: 1}
