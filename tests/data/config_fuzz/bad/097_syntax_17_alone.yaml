zz_fuzz: |
 bad
indent
  x: 1
