scenario: {name: ring}
sumo: {netconvert: "net\tconvert"}
