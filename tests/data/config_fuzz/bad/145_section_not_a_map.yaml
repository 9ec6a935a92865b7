env: 3
