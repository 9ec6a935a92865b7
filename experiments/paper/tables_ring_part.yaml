# The ring's table of tables.yaml at 10 seeds without MADDPG (whose 10 runs are the slowest of the
# suite, about 8.5 min each on 2 cores): the same label, overrides and run names, so that they
# share tables.yaml's output directory and a later tables.yaml sweep runs only what is missing.
#   cavg sweep --config experiments/paper/tables_ring_part.yaml --out sweeps/tables --jobs 2
name: paper-tables-ring-part
scenarios:
  ring:                    # 22 vehicles, 16 CAVs (the paper's figure caption), target 30 km/h
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.7273, traffic.max_agents: 16}
methods: [idm, ddpg, ppo, mappo, marl_cavg]
seeds: 10
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
