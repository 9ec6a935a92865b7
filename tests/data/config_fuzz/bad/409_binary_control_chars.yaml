seed: 1
: 4
