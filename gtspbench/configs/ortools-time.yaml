# OR-Tools against its time limit: n100-m20 (30 instances) at 1, 10 and 30 s wall clock.
families: [n100-m20]
instances: 0-29
solvers: [ortools]
seeds: [0]
budget:
  - {time_limit: 1}
  - {time_limit: 10}
  - {time_limit: 30}
tables: [summary]
reports: [tables]  # committed (`gtspbench rebuild`)
