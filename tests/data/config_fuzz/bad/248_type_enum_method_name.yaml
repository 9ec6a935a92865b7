method:
  name: RING
