zz_fuzz: "unterminated
