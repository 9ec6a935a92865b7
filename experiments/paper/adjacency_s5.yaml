# Part of adjacency.yaml: seeds 1-5 of its 10, the same labels, overrides and run names, so that a later
# adjacency.yaml sweep into the same directory runs only seeds 6-10 (issue: the ablations at the protocol).
#   cavg sweep --config experiments/paper/adjacency_s5.yaml --out sweeps/adjacency --jobs 1
name: adjacency-s5
scenarios:
  ring:
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.4, traffic.max_agents: 9}
methods: [marl_cavg]
seeds: 5
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
sweep:
  key: graph.adjacency
  values: [position, velocity, both]
