zz_fuzz: @reserved
