zz: &k seed
*k : 3
