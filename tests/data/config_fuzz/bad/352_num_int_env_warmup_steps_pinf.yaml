env:
  warmup_steps: .inf
