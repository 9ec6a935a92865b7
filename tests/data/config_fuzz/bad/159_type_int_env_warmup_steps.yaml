env:
  warmup_steps: [1, 2]
