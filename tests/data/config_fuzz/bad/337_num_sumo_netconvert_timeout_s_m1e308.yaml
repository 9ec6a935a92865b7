sumo:
  netconvert_timeout_s: -1e308
