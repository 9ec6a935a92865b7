# The figure-eight part of baselines_eight_merge.yaml (same labels and run names), rerun after
# the eight's discount became 0.999 (experiments/eight-v0.yaml):
#   cavg sweep --config experiments/paper/baselines_eight.yaml --out sweeps/beight --jobs 2
name: paper-eight-baselines
scenarios:
  figure_eight:
    config: ../eight-v0.yaml
    set: {env.target_speed_mps: 8.333333333333334}
methods: [ddpg, ppo, maddpg, mappo]
seeds: 2
set:
  train.episodes: 100
  eval.episodes: 3
