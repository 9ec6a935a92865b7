env:
  warmup_steps: -1
