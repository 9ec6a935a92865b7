{seed: 3, scenario: {name: ring, ring: {length_m: [220, 270]}}}
