# Seeds 3-5 of the ring's baselines (ring_baselines.yaml has seeds 1 and 2), so that every method
# of the ring has the 5 seeds of claim.yaml. Same scenario label, overrides and run names as
# tables.yaml.
#   cavg sweep --config experiments/paper/ring_baselines_more.yaml --out sweeps/ringb345 --jobs 2
name: paper-ring-baselines-seeds-3-5
scenarios:
  ring:
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.7273, traffic.max_agents: 16}
methods: [ppo, mappo, ddpg, maddpg]   # the cheapest first
seeds: [3, 4, 5]
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
