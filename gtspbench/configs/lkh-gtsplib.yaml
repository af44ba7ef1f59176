# GLKH's quality bar: every symmetric GTSPLIB instance with at most 200 vertices (GLKH reaches
# the best-known value on each), lkh under its own stopping rule, 3 seeds.
families: [gtsplib]
gtsplib: {max_vertices: 200, symmetric: true}
solvers: [lkh]
seeds: [0, 1, 2]
tables: [gtsplib, summary]
reports: [tables]  # committed (`gtspbench rebuild`)
