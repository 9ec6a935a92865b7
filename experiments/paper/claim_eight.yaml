# The figure-eight part of claim.yaml (same scenario label, overrides and run names, so a full
# claim or tables sweep can reuse its runs), rerun after the eight's discount became 0.999
# (experiments/eight-v0.yaml):
#   cavg sweep --config experiments/paper/claim_eight.yaml --out sweeps/claim_eight --jobs 2
name: paper-claim-eight
scenarios:
  figure_eight:            # 14 vehicles, 7 CAVs, target 30 km/h (the caption; eight-v0 has 25)
    config: ../eight-v0.yaml
    set: {env.target_speed_mps: 8.333333333333334}
methods: [idm, marl_cavg]
seeds: 5
set:
  train.episodes: 100
  eval.episodes: 3
