human:
  noise_scaling: bogus
