# Time to quality where a robot planner's latency budget bites (`gtspbench time-to-quality
# --config time-to-quality-robots`, written to results/time-to-quality/time-to-quality-robots/):
# the robot families (warehouse and indoor: shortest paths on a floor plan; dubins: asymmetric
# Dubins-car costs) and n500-m100 beside them for size, instances 0-9, every anytime solver at
# the limits a planner has, 2 ms to 1 s (the main time-to-quality study goes to 10 s on the
# paper's families), ortools from 100 ms (its model build), and MMFL's cheap decode settings
# (it refuses asymmetric costs, so no dubins point).  No exact entry: the bench study's exact
# runs on the same instances give the time to proof and the references.  Runs go limit by
# limit (`order: limit`), one worker: 15 min 39 s on the 2-core build machine (AMD EPYC).
families: [warehouse, indoor, dubins, n500-m100]
instances: 0-9
seeds: [0]
order: limit
workers: 1
budget:
  - {time_limit: 0.002}
  - {time_limit: 0.005}
  - {time_limit: 0.01}
  - {time_limit: 0.02}
  - {time_limit: 0.05}
  - {time_limit: 0.1}
  - {time_limit: 0.2}
  - {time_limit: 0.5}
  - {time_limit: 1}
solvers:
  - insertion
  - lkh
  - alns
  - memetic
  - pyvrp
  - {name: ortools, budget: {time_limit: 0.1}}
  - {name: ortools, budget: {time_limit: 0.2}}
  - {name: ortools, budget: {time_limit: 0.5}}
  - {name: ortools, budget: {time_limit: 1}}
  - {name: mmfl, label: "mmfl:greedy-x1", options: {mode: greedy, augment: 1, threads: 1}}
  - {name: mmfl, label: "mmfl:greedy-x8", options: {mode: greedy, augment: 8, threads: 1}}
  - {name: mmfl, label: "mmfl:sample16-x8", options: {mode: sample, samples: 16, augment: 8, threads: 1}}
reports: [time-to-quality]  # committed (`gtspbench rebuild`): results/time-to-quality/time-to-quality-robots/
sections: {time-to-quality-robots: readme.md}
