"seed": 4
'env': {"horizon": 50}
