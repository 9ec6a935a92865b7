# The paper's claim on the ring at the paper's full protocol: MARL-CAVG against IDM, 10 seeds,
# 100 training episodes. The same runs as tables.yaml's ring rows (same label, overrides and run
# names), so that they share tables.yaml's output directory.
#   cavg sweep --config experiments/paper/claim_ring.yaml --out sweeps/tables --jobs 2
name: paper-claim-ring
scenarios:
  ring:                    # 22 vehicles, 16 CAVs (the paper's figure caption), target 30 km/h
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.7273, traffic.max_agents: 16}
methods: [idm, marl_cavg]
seeds: 10
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
