# The learned baselines of the figure-eight and merge tables (paper_results.md) at the paper's 100
# training episodes, 2 seeds: the same runs as tables.yaml's rows (same labels, overrides and run
# names), to set beside experiments/paper/claim.yaml's MARL-CAVG and IDM.
#   cavg sweep --config experiments/paper/baselines_eight_merge.yaml --out sweeps/baselines --jobs 2
name: paper-eight-merge-baselines
scenarios:
  figure_eight:
    config: ../eight-v0.yaml
    set: {env.target_speed_mps: 8.333333333333334}
  merge:
    config: ../merge-v2.yaml
methods: [ddpg, ppo, maddpg, mappo]
seeds: 2
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
