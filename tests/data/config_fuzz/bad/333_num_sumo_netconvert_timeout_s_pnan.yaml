sumo:
  netconvert_timeout_s: .nan
