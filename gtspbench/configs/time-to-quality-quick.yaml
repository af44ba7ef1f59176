# The reduced time-to-quality study that was run (`gtspbench run --config time-to-quality-quick`):
# n100-m20 and n200-m40, instances 0-9, every limit of time-to-quality.yaml, the anytime
# solvers and the neural decode settings but 256 samples x8 (about 80 s per instance on the
# loaded CPU); no exact runs (the stored exact runs give the time to
# proof).  Its runs are a subset of time-to-quality's, so `gtspbench time-to-quality`
# (default --config time-to-quality) reports them.
families: [n100-m20, n200-m40]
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
  - {time_limit: 2}
  - {time_limit: 5}
  - {time_limit: 10}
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
  - {name: ortools, budget: {time_limit: 2}}
  - {name: ortools, budget: {time_limit: 5}}
  - {name: ortools, budget: {time_limit: 10}}
  - {name: mmfl, label: "mmfl:greedy-x1", options: {mode: greedy, augment: 1, threads: 1}}
  - {name: mmfl, label: "mmfl:greedy-x8", options: {mode: greedy, augment: 8, threads: 1}}
  - {name: mmfl, label: "mmfl:sample16-x8", options: {mode: sample, samples: 16, augment: 8, threads: 1}}
  - {name: mmfl, label: "mmfl:sample64-x8", options: {mode: sample, samples: 64, augment: 8, threads: 1}}
