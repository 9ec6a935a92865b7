scenario: {name: ring}
env: {horizon: !!str 100}
