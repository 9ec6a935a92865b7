scenario: {ring: {length_m: [[220], 230]}}
