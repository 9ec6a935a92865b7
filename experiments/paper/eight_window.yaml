# A variant of the figure eight's claim: MARL-CAVG against IDM with a 300 s control window
# (horizon 3000 steps of 0.1 s) against the tables' 150 s (horizon 1500, scenarios.md section 3),
# both from rest. The eight's crossing is held about 98 % of the time by 14 evenly spread
# vehicles; only platoons that cross back to back go faster, and forming one takes a large part
# of a 150 s episode. This asks whether a longer window lets the learned policy form them.
# Context beside the tables, not a table of the paper.
#   cavg sweep --config experiments/paper/eight_window.yaml --out sweeps/eight-window --jobs 2
name: eight-window
scenarios:
  figure_eight_300s:
    config: ../eight-v0.yaml
    set: {env.target_speed_mps: 8.333333333333334, env.horizon: 3000}
methods: [idm, marl_cavg]
seeds: 5
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
