# `make bench-quick`: 3 instances per family, every available solver, 1 s per 20 clusters.
families: [all]
instances: 0-2
solvers: [available]
seeds: [0]
budget: {time_per_cluster: 0.05}
workers: 1
solver_budgets:
  exact: {time_limit: 30}
