env:
  cav_relative_features: [true]
