traffic:
  vehicles: 0x
