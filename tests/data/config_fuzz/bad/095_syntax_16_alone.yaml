- a
zz_fuzz: 1
