env:
  cav_relative_features: maybe
