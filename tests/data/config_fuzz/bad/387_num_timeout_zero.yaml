sumo: {netconvert_timeout_s: 0}
