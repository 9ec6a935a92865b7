graph:
  scan_scale_m: .nan
