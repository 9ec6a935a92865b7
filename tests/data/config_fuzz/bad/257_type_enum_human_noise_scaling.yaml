human:
  noise_scaling: 3
