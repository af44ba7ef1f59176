# The GTSPLIB table: every shared instance with at most 200 vertices (symmetric and AGTSP),
# every available solver at 1 s per 20 clusters; `exact` (symmetric only) at 60 s; the
# neural solvers make one inference pass (their capabilities say they take no time limit).
families: [gtsplib]
gtsplib: {max_vertices: 200}
solvers: [available]
seeds: [0]
budget: {time_per_cluster: 0.05}
solver_budgets:
  exact: {time_limit: 60}
