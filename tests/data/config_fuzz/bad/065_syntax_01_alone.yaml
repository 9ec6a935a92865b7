zz_fuzz: {a: 1
