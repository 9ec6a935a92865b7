# Visualisation: velocity vs time and space-time diagram on the ring with automation switched on
# part way through the evaluation (all vehicles human before, CAVs controlled after), target
# 20 km/h, 8 heads. The paper shows 200 steps; at 0.1 s per step that is too short a window to
# see waves dissolve, so the evaluation runs the full 300 s horizon and switches at 150 s.
name: visualisation
scenarios:
  ring:
    config: ../ring-v0.yaml
    # CAVs: a learned residual on car following capped at v0 = 3 m/s, below the ring's
    # 3.45 m/s uniform-flow speed (README, "Waves"); chosen on pilot seeds 301-303.
    set: {traffic.penetration: 0.4, traffic.max_agents: 9, env.target_speed_mps: 5.555555555555555,
          env.action_mode: idm_residual, env.residual_v0_mps: 3.0}
methods: [idm, marl_cavg]
seeds: 1
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  model.heads: 8
  eval.episodes: 1
  eval.automation_on_s: 150
