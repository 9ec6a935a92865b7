zz_fuzz: 'unterminated
