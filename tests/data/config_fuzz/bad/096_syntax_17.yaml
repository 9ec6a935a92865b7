# merge-v0 (scenarios.md section 4): on-ramp merge, highway inflow 1000 veh/h of which 25 % CAVs,
# ramp 100 veh/h humans. traffic.vehicles does not apply to this open network.
# SUMO files: networks/merge-v0/, sumo_cfg/merge-v0/ (tools/regen_networks.sh).
seed: 1
zz_fuzz: |
 bad
indent
  x: 1
scenario:
  name: merge
  merge:
    inflow_vph: 1000
    ramp_inflow_vph: 100
    highway_lanes: 1
    merge_lanes: 1
    speed_limit_mps: 30
traffic:
  penetration: 0.25
  max_agents: 24
env:
  horizon: 600
  warmup_steps: 1200
  sim_step_s: 0.1
  target_speed_mps: 8.333333333333334  # 30 km/h
  action_min_mps2: -1.5
  action_max_mps2: 1.5
method:
  name: marl_cavg
