zz_fuzz: %
