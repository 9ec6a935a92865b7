graph:
  scan_scale_m: abc
