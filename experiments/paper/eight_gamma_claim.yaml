# An experiment: the figure-eight part of claim.yaml (same scenario, overrides and run names) with
# the discount 0.999 and lambda 0.97 (Flow's values for the eight) instead of 0.99 and 0.95. It
# did not lift MARL-CAVG on the table seeds (docs/calibration.md, "Discount"), so the eight keeps 0.99.
#   cavg sweep --config experiments/paper/eight_gamma_claim.yaml --out sweeps/eight_gamma_claim --jobs 2
name: paper-eight-gamma-claim
scenarios:
  figure_eight:            # 14 vehicles, 7 CAVs, target 30 km/h (the caption; eight-v0 has 25)
    config: ../eight-v0.yaml
    set: {env.target_speed_mps: 8.333333333333334}
methods: [idm, marl_cavg]
seeds: 5
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
  train.gamma: 0.999
  train.gae_lambda: 0.97
