sumo: {network_dir: {a: b}}
