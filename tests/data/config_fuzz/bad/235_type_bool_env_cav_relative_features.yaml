env:
  cav_relative_features: 2
