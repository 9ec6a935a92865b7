# An experiment: the figure-eight part of baselines_eight_merge.yaml with the discount 0.999 and
# lambda 0.97 instead of 0.99 and 0.95 (docs/calibration.md, "Discount").
#   cavg sweep --config experiments/paper/eight_gamma_baselines.yaml --out sweeps/eight_gamma_baselines --jobs 2
name: paper-eight-gamma-baselines
scenarios:
  figure_eight:
    config: ../eight-v0.yaml
    set: {env.target_speed_mps: 8.333333333333334}
methods: [ddpg, ppo, maddpg, mappo]
seeds: 2
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
  train.gamma: 0.999
  train.gae_lambda: 0.97
