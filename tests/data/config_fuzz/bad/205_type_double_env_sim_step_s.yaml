env:
  sim_step_s: true
