scenario: {name: ring}
env: {cav_relative_features: "true"}
