# The CI regression sweep: deterministic (work limits, never clocks), 1 instance per family,
# every solver that is deterministic on a CPU. `exact` is left out: its work unit (MIP
# solves) does not bound its time on n200-m40, and its optima are checked by its own tests.
families: [paper, warehouse, indoor, dubins]  # not the scale-up families: a CI job, not a benchmark
instances: 0
seeds: [0]
solvers:
  - insertion
  - {name: lkh, budget: {work_limit: 100}}            # LKH trials in all (RUNS x MAX_TRIALS)
  - {name: alns, budget: {work_limit: 2000}}          # ALNS iterations
  - {name: memetic, budget: {work_limit: 10}}         # generations
  - {name: ortools, budget: {work_limit: 200}}        # routing solutions (solution_limit)
  - {name: pyvrp, budget: {work_limit: 200}}          # HGS iterations
  - mmfl                                              # greedy multi-start, x8 augmentation
  - mmfl-nofusion
  - pomo
