# The quality bar of GLNS's benchmark: its 45 GTSPLIB instances (31pr152 to 217vm1084, at most
# 1,100 vertices; gtspbench.instances.best_known holds their published best-known costs) x 10 seeds, each
# solver under its own stopping rule (no time limit: the "default" budget).  GLNS.jl's own
# anchor on them (default mode, 10 runs each, Apple M4 Pro): mean gap 0.048% to the best known,
# 339 of 450 runs at it.
families: [gtsplib]
gtsplib:
  instances: >-
    31pr152,32u159,35ftv170,35si175,36brg180,39rat195,40d198,40kroa200,40krob200,41gr202,
    45ts225,45tsp225,46gr229,46pr226,53gil262,53pr264,56a280,60pr299,64lin318,65rbg323,
    72rbg358,80rd400,81rbg403,84fl417,87gr431,88pr439,89pcb442,89rbg443,99d493,107ali535,
    107att532,107si535,113pa561,115rat575,115u574,131p654,132d657,134gr666,145u724,157rat783,
    200dsj1000,201pr1002,207si1032,212u1060,217vm1084
solvers: [alns, memetic, lkh]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
tables: [gtsplib, summary]
reports: [tables]  # committed (`gtspbench rebuild`)
