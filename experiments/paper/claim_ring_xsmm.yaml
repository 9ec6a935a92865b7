# The ring's 10-seed claim (claim_ring.yaml) re-run with the libxsmm GEMM backend, to decide the
# default backend on evidence (docs/performance.md, "Choosing the default"). Only MARL-CAVG: IDM has
# no network, its runs do not depend on the backend.
#   cavg sweep --config experiments/paper/claim_ring_xsmm.yaml --out sweeps/claim-ring-xsmm --jobs 1
name: paper-claim-ring-xsmm
scenarios:
  ring:                    # 22 vehicles, 16 CAVs (the paper's figure caption), target 30 km/h
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.7273, traffic.max_agents: 16}
methods: [marl_cavg]
seeds: 10
set:
  train.episodes: 100
  eval.episodes: 3
  nn.backend: xsmm
