# The main job (tools/run_main.sh): MARL-CAVG on the ring, 4 CAVs of 22 (ring-v0), with a short
# training default of 20 episodes (the paper trains 100: --set train.episodes=100), then a
# deterministic evaluation over 3 fresh seeds with the space-time CSV.
seed: 1
scenario:
  name: ring
  ring: {length_m: 230}
traffic: {vehicles: 22, penetration: 0.18}
env: {horizon: 3000, warmup_steps: 750, target_speed_mps: 8.333333333333334}
graph: {scan_scale_m: 40, max_neighbors: 6, adjacency: both}
model: {heads: 8}
method: {name: marl_cavg}
train: {episodes: 20, episodes_per_update: 1}
eval: {episodes: 3}
