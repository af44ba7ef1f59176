# The default sweep of `make bench`: the 13 families x 30 instances, every available solver,
# one seed, equal wall-clock budgets per instance size: 1 s per 20 clusters (0.05 s per
# cluster, the depot's included). The paper does not disclose its baselines' budgets.
families: [all]
instances: 0-29
solvers: [available]
seeds: [0]
budget: {time_per_cluster: 0.05}
workers: 1
solver_budgets:
  exact: {time_limit: 60}
# `exact` starts from its own heuristic (never from a store's tour).
tables: [table1_scale, table2_grouping, table3_group_size, table4_ablation, table5_robotics, table6_scale_up,
         summary, paired, certificates]
# the committed reports (`gtspbench rebuild`), and the README/docs sections they fill
reports: [tables, claims, family-figures, route-maps, performance-profile, gap-vs-n, gap-distributions]
sections: {table1: table1_scale.md}
