# REDUCED version of ../heads.yaml (3 seeds, 15 training episodes; budget in ../README.md).
name: heads-reduced
scenarios:
  ring:
    config: ../../ring-v0.yaml
    set: {traffic.penetration: 0.4, traffic.max_agents: 9}
methods: [marl_cavg]
seeds: 3
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 15
  eval.episodes: 1
sweep:
  key: model.heads
  values: [0, 2, 4, 6, 8, 10]
