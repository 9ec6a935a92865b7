scenario:
  name: [ring]
