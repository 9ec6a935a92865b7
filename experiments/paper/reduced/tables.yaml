# REDUCED version of ../tables.yaml (3 seeds, 15 training episodes, 1 evaluation episode; the
# budget is worked out in ../README.md). The paper's three tables: 6 methods x ring, figure eight,
# merge.   cavg sweep --config experiments/paper/reduced/tables.yaml --out sweeps/reduced-tables
#   cavg report --sweep sweeps/tables --out reports/tables
name: paper-tables-reduced
scenarios:
  ring:                    # 22 vehicles, 16 CAVs (the paper's figure caption), target 30 km/h
    config: ../../ring-v0.yaml
    set: {traffic.penetration: 0.7273, traffic.max_agents: 16}
  figure_eight:            # 14 vehicles, 7 CAVs, target 30 km/h (the caption; eight-v0 has 25)
    config: ../../eight-v0.yaml
    set: {env.target_speed_mps: 8.333333333333334}
  merge:                   # PR 0.25, horizon 600, target 30 km/h; inflow 2000 veh/h (merge-v2)
    config: ../../merge-v2.yaml
methods: [idm, ddpg, ppo, maddpg, mappo, marl_cavg]
seeds: 3
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 15
  train.update_every_steps: 10   # DDPG/MADDPG: a gradient step every 10 env steps (budget)
  eval.episodes: 1
