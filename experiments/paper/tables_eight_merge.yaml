# The paper's tables on the figure eight and the merge: every method, 10 seeds, 100 episodes
# (the runs of tables.yaml on these two scenarios, with the same labels, overrides and names, so
# that they can share tables.yaml's output directory; its seeds 1-5 are the 5-seed tables of
# experiments/results/tables-eight-merge and tables-merge).
#   cavg sweep --config experiments/paper/tables_eight_merge.yaml --out sweeps/tables --jobs 2
name: paper-tables-eight-merge
scenarios:
  figure_eight:            # 14 vehicles, 7 CAVs, target 30 km/h (the caption; eight-v0 has 25)
    config: ../eight-v0.yaml
    set: {env.target_speed_mps: 8.333333333333334}
  merge:                   # PR 0.25, horizon 600, target 30 km/h; inflow 2000 veh/h (merge-v2)
    config: ../merge-v2.yaml
methods: [idm, ddpg, ppo, maddpg, mappo, marl_cavg]
seeds: 10
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
