seed: 1
scenario:
  name: sumo
  ring:
    length_m: 230.0
    lanes: 1
    speed_limit_mps: 30.0
  figure_eight:
    radius_m: 30.0
    lanes: 1
    speed_limit_mps: 30.0
  merge:
    inflow_vph: 2000.0
    ramp_inflow_vph: 100.0
    inflow_length_m: 100.0
    premerge_length_m: 500.0
    postmerge_length_m: 100.0
    ramp_inflow_length_m: 100.0
    merge_length_m: 100.0
    highway_lanes: 1
    merge_lanes: 1
    speed_limit_mps: 30.0
    highway_depart_speed_mps: 10.0
    ramp_depart_speed_mps: 7.5
  sumo:
    config: "../../../sumo_cfg/grid4x4/grid4x4.sumocfg"
    net: ""
    routes: []
    additional: []
    v_max_mps: 0.0
    merge_reward: false
traffic:
  vehicles: 22
  penetration: 0.25
  max_agents: 96
  cav_min_gap_m: 1.0
  cav_speed_mode: 31
  cav_vtypes: ["car"]
human:
  v0_mps: 30.0
  time_headway_s: 1.0
  a_max_mps2: 1.0
  b_mps2: 1.5
  delta: 4.0
  s0_m: 2.0
  noise_std: 0.2
  noise_scaling: per_step
  controller: sumo
  speed_mode: 31
  vtype:
    accel_mps2: 1.0
    decel_mps2: 1.5
    min_gap_m: 0.0
    tau_s: 1.0
    speed_dev: 0.0
    sigma: 0.5
    car_follow_model: IDM
env:
  horizon: 1000
  warmup_steps: 3000
  sim_step_s: 0.1
  sims_per_step: 1
  target_speed_mps: 8.333333333333334
  action_min_mps2: -3.0
  action_max_mps2: 3.0
  action_mode: idm_residual
  residual_v0_mps: 0.0
  residual_time_headway_s: 0.0
  residual_a_max_mps2: 0.0
  w_v: 1.0
  w_a: 4.0
  w_h: 0.1
  accel_threshold_mps2: 0.0
  t_min_s: 1.0
  collision_penalty: -1.0
  cav_relative_features: false
  reward_waiting_at_zero: false
  lookahead_m: 200.0
graph:
  scan_scale_m: 40.0
  max_neighbors: 6
  adjacency: both
  length_scale_m: 4.0
  amplitude: 1.0
model:
  hidden: 64
  heads: 8
  head_dim: 8
  init_log_std: -0.5
nn:
  backend: eigen
method:
  name: marl_cavg
train:
  episodes: 100
  episodes_per_update: 1
  epochs: 4
  minibatch: 4096
  minibatches: 32
  lr: 3e-04
  gamma: 0.99
  gae_lambda: 0.95
  clip: 0.2
  vf_coef: 0.5
  ent_coef: 0.0
  max_grad_norm: 0.5
  normalize_advantages: true
  reward_scale: 0.01
  checkpoint_every: 5
  replay_size: 200000
  batch_size: 256
  tau: 0.005
  exploration_std: 0.2
  noise_anticorrelation: 0.0
  warm_start_uniform: false
  warm_start_steps: 1000
  update_every_steps: 4
eval:
  episodes: 3
  automation_on_s: 0.0
  spacetime_every: 1
sumo:
  netconvert: "netconvert"
  network_dir: ""
  netconvert_timeout_s: 120.0
