zz_fuzz: ]
