---
# ring-v0 (scenarios.md section 2): Sugiyama ring, 22 vehicles, 4 of them CAVs (PR 0.18).
# SUMO files: networks/ring-v0/, sumo_cfg/ring-v0/ (tools/regen_networks.sh).
seed: 1
scenario:
  name: ring
  ring:
    length_m: 230
    lanes: 1
    speed_limit_mps: 30
traffic:
  vehicles: 22
  penetration: 0.18
  max_agents: 4
env:
  horizon: 3000
  warmup_steps: 750
  sim_step_s: 0.1
  target_speed_mps: 8.333333333333334  # 30 km/h
  action_min_mps2: -1.0
  action_max_mps2: 1.0
method:
  name: marl_cavg
...
