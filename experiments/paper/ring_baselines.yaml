# The learned baselines of the ring table (paper_results.md) at the paper's 100 training episodes,
# 2 seeds: the same runs as tables.yaml's ring rows (same label, overrides and run names).
#   cavg sweep --config experiments/paper/ring_baselines.yaml --out sweeps/ring_baselines --jobs 2
name: paper-ring-baselines
scenarios:
  ring:
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.7273, traffic.max_agents: 16}
methods: [idm, ddpg, ppo, maddpg, mappo]
seeds: 2
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
