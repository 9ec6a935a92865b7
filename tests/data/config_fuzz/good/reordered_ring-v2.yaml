method:
  name: marl_cavg
env:
  horizon: 3000
  warmup_steps: 750
  sim_step_s: 0.1
  target_speed_mps: 8.333333333333334  # 30 km/h
  action_min_mps2: -1.0
  action_max_mps2: 1.0
traffic:
  vehicles: 22
  penetration: 0.77
  max_agents: 17
scenario:
  name: ring
  ring:
    length_m: 230
    lanes: 1
    speed_limit_mps: 30
seed: 1
