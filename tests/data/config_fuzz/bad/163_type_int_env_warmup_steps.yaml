env:
  warmup_steps: 1e3
