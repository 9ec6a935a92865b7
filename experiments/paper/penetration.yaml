# Ablation: return vs penetration rate on the ring (DDPG, MADDPG, MARL-CAVG), target 30 km/h.
name: penetration
scenarios:
  ring:
    config: ../ring-v0.yaml
    set: {traffic.max_agents: 22}
methods: [ddpg, maddpg, marl_cavg]
seeds: 10
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
sweep:
  key: traffic.penetration
  values: [0.2, 0.4, 0.6, 0.8, 1.0]
