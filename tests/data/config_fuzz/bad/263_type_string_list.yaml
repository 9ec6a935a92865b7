sumo: {netconvert: [a, b]}
