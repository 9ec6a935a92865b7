scenario: {name: ring}
sumo: {netconvert: "netconvert\0"}
