env:
  warmup_steps: 2147483648
