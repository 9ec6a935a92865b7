traffic: {vehicles: 1, penetration: 0.4}
