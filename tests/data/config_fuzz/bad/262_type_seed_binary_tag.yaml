seed: !!binary AAAA
