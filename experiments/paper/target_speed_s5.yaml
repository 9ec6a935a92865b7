# Part of target_speed.yaml: seeds 1-5 of its 10, the same labels, overrides and run names, so that a later
# target_speed.yaml sweep into the same directory runs only seeds 6-10 (issue: the ablations at the protocol).
#   cavg sweep --config experiments/paper/target_speed_s5.yaml --out sweeps/target_speed --jobs 1
name: target-speed-s5
scenarios:
  ring:
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.4, traffic.max_agents: 9, env.target_speed_mps: 5.555555555555555}
methods: [ddpg, ppo, maddpg, mappo, marl_cavg]
seeds: 5
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
eval:
  key: env.target_speed_mps
  values: [8.333333333333334, 11.11111111111111, 16.666666666666668, 22.22222222222222,
           27.77777777777778, 33.333333333333336]
