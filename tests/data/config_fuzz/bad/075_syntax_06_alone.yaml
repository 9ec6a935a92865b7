zz_fuzz: }
