scenario: {name: merge, merge: {inflow_vph: 500}}
traffic: {penetration: 0.1}
