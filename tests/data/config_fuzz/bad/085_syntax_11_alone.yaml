zz_fuzz: !<!bad tag> 1
