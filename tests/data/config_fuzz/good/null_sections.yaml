seed: 5
env:
graph: ~
