scenario: {ring: {lanes: 1, lanes: 2}}
