method:
  name: bogus
