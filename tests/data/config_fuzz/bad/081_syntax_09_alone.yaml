zz_fuzz: *undefined_alias
