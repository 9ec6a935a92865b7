# A variant of the merge's claim at Flow's control length: MARL-CAVG against IDM on merge-v2
# with a 750 s control window (horizon 7500 steps of 0.1 s) after the same 300 s warm-up,
# against the tables' 60 s and merge_window.yaml's 300 s. It measures how far holding vehicles
# at the entrance (metering) carries the paper's velocity metric when the window is as long as
# Flow's merge benchmark. Context beside the tables, not a table of the paper.
#   cavg sweep --config experiments/paper/merge_window_750.yaml --out sweeps/merge-window-750 --jobs 2
name: merge-window-750
scenarios:
  merge_750s:
    config: ../merge-v2.yaml
    set: {env.horizon: 7500}
methods: [idm, marl_cavg]
seeds: 5
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
