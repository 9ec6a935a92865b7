human:
  noise_scaling: [ring]
