traffic: {vehicles: 22, penetration: 0.02}
