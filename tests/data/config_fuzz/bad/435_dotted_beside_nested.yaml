scenario: {name: ring}
env.horizon: 120
env: {horizon: 100}
