"a",b
