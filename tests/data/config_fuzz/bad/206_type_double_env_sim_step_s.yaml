env:
  sim_step_s: 1,5
