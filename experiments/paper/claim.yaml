# The paper's claim on all three benchmarks: MARL-CAVG against IDM at the paper's protocol
# (100 training episodes), 5 seeds. The same runs as tables.yaml (same scenario labels, overrides
# and run names), so a later full tables sweep can reuse them.
#   cavg sweep --config experiments/paper/claim.yaml --out sweeps/claim --jobs 2
name: paper-claim
scenarios:
  ring:                    # 22 vehicles, 16 CAVs (the paper's figure caption), target 30 km/h
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.7273, traffic.max_agents: 16}
  figure_eight:            # 14 vehicles, 7 CAVs, target 30 km/h (the caption; eight-v0 has 25)
    config: ../eight-v0.yaml
    set: {env.target_speed_mps: 8.333333333333334}
  merge:                   # PR 0.25, horizon 600, target 30 km/h; inflow 2000 veh/h (merge-v2)
    config: ../merge-v2.yaml
methods: [idm, marl_cavg]
seeds: 5
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
