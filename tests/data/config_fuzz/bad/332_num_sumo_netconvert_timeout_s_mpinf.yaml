sumo:
  netconvert_timeout_s: -.inf
