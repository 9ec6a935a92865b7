sumo:
  netconvert_timeout_s: abc
