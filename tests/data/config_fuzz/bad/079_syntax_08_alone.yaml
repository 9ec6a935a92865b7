zz_fuzz:
	- tab
