# Ablation: attention heads (0 = no attention module), ring, PR 0.4, target 30 km/h.
name: heads
scenarios:
  ring:
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.4, traffic.max_agents: 9}
methods: [marl_cavg]
seeds: 10
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
sweep:
  key: model.heads
  values: [0, 2, 4, 6, 8, 10]
