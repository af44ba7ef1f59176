# Time to quality (`gtspbench report --config time-to-quality`, gtspbench/time_to_quality.py):
# every anytime solver at wall-clock limits from 2 ms to 10 s, each limit its own run (solvers
# plan their search by the limit), each run recording its improvement trajectory; ortools from
# 100 ms (its model build alone takes 10-20 ms at n = 100-200); exact once, its wall time the
# time to proof; the neural decode settings once each (they take no time limit: each is one
# point on the time axis, its time everything from instance to tour, one instance at a time,
# one torch thread like every other solver's one core).
# All 13 families, instances 0-9, and the symmetric GTSPLIB instances up to 200 vertices.
# Wall time on the 2-core build machine: about 4.5 h of anytime solves with 1 worker (5 solvers
# x 18.9 s of limits per instance x 166 instances) plus exact and the neural points; see the
# README's time-to-quality section for the measured estimate.
families: [all, gtsplib]
instances: 0-9
gtsplib: {max_vertices: 200, symmetric: true}
seeds: [0]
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
  - {name: exact, budget: {time_limit: 600}}
  - {name: mmfl, label: "mmfl:greedy-x1", options: {mode: greedy, augment: 1, threads: 1}}
  - {name: mmfl, label: "mmfl:greedy-x8", options: {mode: greedy, augment: 8, threads: 1}}
  - {name: mmfl, label: "mmfl:sample16-x8", options: {mode: sample, samples: 16, augment: 8, threads: 1}}
  - {name: mmfl, label: "mmfl:sample64-x8", options: {mode: sample, samples: 64, augment: 8, threads: 1}}
  - {name: mmfl, label: "mmfl:sample256-x8", options: {mode: sample, samples: 256, augment: 8, threads: 1}}
