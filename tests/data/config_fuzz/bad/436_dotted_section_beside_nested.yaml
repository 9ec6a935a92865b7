scenario.ring: {length_m: 230}
scenario: {name: ring, ring: {length_m: 240}}
