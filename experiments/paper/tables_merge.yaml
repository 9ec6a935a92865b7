# The paper's tables on the merge alone: every method, 5 seeds, 100 episodes (the merge runs of
# tables_eight_merge.yaml, with the same labels, overrides and names). Used to re-run the merge
# after a change of its defaults without re-running the figure eight.
#   cavg sweep --config experiments/paper/tables_merge.yaml --out sweeps/tables-merge --jobs 2
name: paper-tables-merge
scenarios:
  merge:                   # PR 0.25, horizon 600, target 30 km/h; inflow 2000 veh/h (merge-v2)
    config: ../merge-v2.yaml
methods: [idm, ddpg, ppo, maddpg, mappo, marl_cavg]
seeds: 5
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
