zz_fuzz: a: b: c
