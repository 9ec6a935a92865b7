seed: 1
...
---
env: {horizon: 3}
