# A variant of the merge's claim: MARL-CAVG against IDM on merge-v2 with a 300 s control window
# (horizon 3000 steps of 0.1 s) after the same 300 s warm-up, against the tables' 60 s (horizon
# 600, scenarios.md section 4). Flow's merge benchmark controls for 750 s; a 60 s window is a
# fifth of the time its waves take to build. Context beside the tables, not a table of the paper.
#   cavg sweep --config experiments/paper/merge_window.yaml --out sweeps/merge-window --jobs 2
name: merge-window
scenarios:
  merge_300s:
    config: ../merge-v2.yaml
    set: {env.horizon: 3000}
methods: [idm, marl_cavg]
seeds: 5
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
