graph:
  scan_scale_m: 1e400
