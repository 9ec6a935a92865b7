human:
  noise_scaling: {x: 1}
