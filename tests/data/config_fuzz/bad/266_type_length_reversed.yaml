scenario: {ring: {length_m: [270, 220]}}
