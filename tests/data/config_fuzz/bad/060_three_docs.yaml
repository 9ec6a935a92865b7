---
seed: 1
---
seed: 2
---
seed: 3
