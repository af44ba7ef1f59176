families: []
solvers: [insertion]
