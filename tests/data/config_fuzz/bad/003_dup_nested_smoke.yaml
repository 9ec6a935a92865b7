# CI smoke run: MARL-CAVG on the ring for a few updates on a short horizon, then evaluation.
# Seconds, not minutes: `cavg train --config experiments/smoke.yaml --out DIR`.
seed: 1
scenario:
  name: ring
  ring: {length_m: 230}
  ring: {length_m: 230}
traffic: {vehicles: 22, penetration: 0.55}
env: {horizon: 100, warmup_steps: 50}
graph: {scan_scale_m: 40, max_neighbors: 6, adjacency: both}
model: {heads: 2, head_dim: 8, hidden: 32}
method: {name: marl_cavg}
train: {episodes: 3, episodes_per_update: 1, epochs: 2, minibatch: 512, checkpoint_every: 1}
eval: {episodes: 2, automation_on_s: 5}
