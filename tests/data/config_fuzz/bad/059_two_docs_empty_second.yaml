seed: 1
---
