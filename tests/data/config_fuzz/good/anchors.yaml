seed: 2
env: {horizon: &h 100, warmup_steps: *h}
traffic: {vehicles: 20, penetration: 0.5}
