eval: {episodes: 2, automation_on_s: 5}
train: {episodes: 3, episodes_per_update: 1, epochs: 2, minibatch: 512, checkpoint_every: 1}
method: {name: marl_cavg}
model: {heads: 2, head_dim: 8, hidden: 32}
graph: {scan_scale_m: 40, max_neighbors: 6, adjacency: both}
env: {horizon: 100, warmup_steps: 50}
traffic: {vehicles: 22, penetration: 0.55}
scenario:
  name: ring
  ring: {length_m: 230}
seed: 1
