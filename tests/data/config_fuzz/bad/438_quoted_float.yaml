scenario: {name: ring}
train: {lr: '0.001'}
