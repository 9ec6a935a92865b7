zz_fuzz: &a [*a]
