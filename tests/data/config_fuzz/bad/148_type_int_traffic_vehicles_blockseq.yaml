traffic:
  vehicles:
    - 1
