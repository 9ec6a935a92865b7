# eight-v2 (scenarios.md section 3): figure eight, 1 lane(s), 14 vehicles, 7 CAVs
# alternating with humans, target 40 km/h.
# SUMO files: networks/eight-v2/, sumo_cfg/eight-v2/ (tools/regen_networks.sh).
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
  target_speed_mps: 11.11111111111111  # 40 km/h
  action_min_mps2: -3.0
  action_max_mps2: 3.0
# A CAV accelerating at a for one 0.1 s step pays w_a * a = 4a at once; the mean speed of the 14
# vehicles rises by 0.1a / 14, worth w_v * 0.1a / 14 = 0.014a per step afterwards: it pays back
# after 280 steps (28 s) of holding the speed. With gamma 0.99 (a 10 s horizon) a learner
# never accelerates; Flow trains the eight with 0.999 and lambda 0.97. Measured (seed 301, not a
# table seed): MARL-CAVG 3.12 m/s at 0.99, 4.68 m/s at 0.999 (IDM 4.37).
train:
  gamma: 0.999
  gae_lambda: 0.97
method:
  name: marl_cavg
