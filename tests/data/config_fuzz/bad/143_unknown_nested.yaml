scenario:
  ring:
    radius_m: 3
