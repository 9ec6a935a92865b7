env:
  sim_step_s: .nan
