scenario: {name: ring}
env: {horizon: "100"}
