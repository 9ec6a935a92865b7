# Ablation: return vs scan scale SC (m) of the CAVG on the ring, PR 0.4, target 30 km/h.
name: scan-scale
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
  key: graph.scan_scale_m
  values: [10, 20, 40, 60, 80, 120]
