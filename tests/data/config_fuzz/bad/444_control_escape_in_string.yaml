scenario: {name: ring}
sumo: {network_dir: "net\x1bwork"}
