traffic: {vehicles: 22, penetration: 1.0, max_agents: 3}
