scenario: {name: ring}
env: {horizon: !!float 100}
