scenario:
  name: bogus
