graph:
  scan_scale_m: true
