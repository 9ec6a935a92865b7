method:
  name: [ring]
