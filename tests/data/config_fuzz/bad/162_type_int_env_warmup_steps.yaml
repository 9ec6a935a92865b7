env:
  warmup_steps: 2.5
