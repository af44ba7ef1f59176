# Gap against time for the anytime solvers (figure gap-vs-time.png): n100-m20 instances 0-9 at
# wall-clock limits of 0.1, 0.3, 1, 3 and 10 s.
families: [n100-m20]
instances: 0-9
solvers: [lkh, alns, memetic, ortools, pyvrp]
seeds: [0]
budget:
  - {time_limit: 0.1}
  - {time_limit: 0.3}
  - {time_limit: 1}
  - {time_limit: 3}
  - {time_limit: 10}
tables: [summary]
reports: [tables, gap-vs-time]  # committed (`gtspbench rebuild`)
