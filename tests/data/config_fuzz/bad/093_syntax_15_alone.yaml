zz_fuzz:
  a: 1
   b: 2
