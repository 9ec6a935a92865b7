# eight-v0 (scenarios.md section 3): figure eight, 1 lane(s), 14 vehicles, 7 CAVs
# alternating with humans, target 25 km/h.
# SUMO files: networks/eight-v0/, sumo_cfg/eight-v0/ (tools/regen_networks.sh).
seed: 1
scenario:
  name: figure_eight
  figure_eight:
    radius_m: 30
    lanes: 1
    speed_limit_mps: 30
traffic:
  vehicles: 14
  penetration: 0.5
  max_agents: 7
env:
  horizon: 1500
  warmup_steps: 0
  sim_step_s: 0.1
  target_speed_mps: 6.944444444444445  # 25 km/h
  action_min_mps2: -3.0
  action_max_mps2: 3.0
method:
  name: marl_cavg
