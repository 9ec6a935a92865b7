graph:
  scan_scale_m: .inf
