env:
  warmup_steps: 12abc
