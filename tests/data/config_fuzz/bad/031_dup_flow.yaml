env: {horizon: 10, warmup_steps: 2, horizon: 20}
