scenario:
  name: RING
