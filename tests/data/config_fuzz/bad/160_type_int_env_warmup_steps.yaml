env:
  warmup_steps: {}
