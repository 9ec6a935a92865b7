env:
  cav_relative_features: 'yes please'
