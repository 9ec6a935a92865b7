sumo:
  netconvert_timeout_s: {a: 1}
