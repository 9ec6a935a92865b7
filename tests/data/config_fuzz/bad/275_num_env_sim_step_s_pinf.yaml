env:
  sim_step_s: .inf
