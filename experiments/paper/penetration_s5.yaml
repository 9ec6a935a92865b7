# Part of penetration.yaml: seeds 1-5 of its 10, the same labels, overrides and run names, so that a later
# penetration.yaml sweep into the same directory runs only seeds 6-10 (issue: the ablations at the protocol).
#   cavg sweep --config experiments/paper/penetration_s5.yaml --out sweeps/penetration --jobs 1
name: penetration-s5
scenarios:
  ring:
    config: ../ring-v0.yaml
    set: {traffic.max_agents: 22}
methods: [ddpg, maddpg, marl_cavg]
seeds: 5
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
sweep:
  key: traffic.penetration
  values: [0.2, 0.4, 0.6, 0.8, 1.0]
