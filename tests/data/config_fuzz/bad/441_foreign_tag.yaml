scenario: {name: ring}
env: {horizon: !python/object 100}
