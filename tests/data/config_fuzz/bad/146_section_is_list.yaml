env: [horizon, 3]
