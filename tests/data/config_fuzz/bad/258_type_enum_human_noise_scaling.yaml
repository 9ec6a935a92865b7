human:
  noise_scaling: RING
