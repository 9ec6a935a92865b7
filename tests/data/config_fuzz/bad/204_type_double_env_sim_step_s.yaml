env:
  sim_step_s: 'text'
