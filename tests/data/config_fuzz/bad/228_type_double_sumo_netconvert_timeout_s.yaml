sumo:
  netconvert_timeout_s: [1, 2]
