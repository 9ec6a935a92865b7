zz_fuzz: `reserved
