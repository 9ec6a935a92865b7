zz_fuzz: [1, 2
