env:
  sim_step_s: -1e308
