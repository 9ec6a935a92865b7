# A user scenario (scenarios.md section 9; README "Your own network"): a netgenerate 4 x 4 grid of
# two-lane 50 km/h streets, 200 m blocks, 12 signalised junctions, random trips every 0.6 s
# (sumo_cfg/grid4x4/grid4x4.sumocfg). About 250 vehicles drive in the network after the 300 s
# warm-up; a quarter of them become CAVs (up to traffic.max_agents controlled at once).
seed: 1
scenario:
  name: sumo
  sumo:
    config: ../sumo_cfg/grid4x4/grid4x4.sumocfg
traffic:
  cav_vtypes: [car]
  penetration: 0.25
  max_agents: 96
env:
  warmup_steps: 3000
  horizon: 1000
method:
  name: marl_cavg
