# A small version of the default sweep, for `make bench-quick`: the three smallest scale families
# x 3 instances, eight solvers (the neural ablations left out), 1 s per 20 clusters as in
# bench, exact at 5 s. About 1.5 minutes on 2 cores with numba's kernels cached; compiling them
# (once after a change under solvers/) adds 1.5 to 4 minutes, by the machine's load (README: Set-up).
families: [n20-m4, n50-m10, n100-m20]
instances: 0-2
solvers: [insertion, lkh, alns, memetic, ortools, pyvrp, exact, mmfl]
seeds: [0]
budget: {time_per_cluster: 0.05}
workers: 1
solver_budgets:
  exact: {time_limit: 5}
