# Time to quality (`gtspbench report --config time-to-quality`, gtspbench/publish/time_to_quality.py):
# every anytime solver at wall-clock limits from 2 ms to 10 s, each limit its own run (solvers
# plan their search by the limit), each run recording its improvement trajectory; ortools from
# 100 ms (its model build alone takes 10-20 ms at n = 100-200); exact once, its wall time the
# time to proof; the neural decode settings once each (they take no time limit: each is one
# point on the time axis, its time everything from instance to tour, one instance at a time,
# one torch thread like every other solver's one core).
# The paper's 13 families, instances 0-9, and the 48 symmetric GTSPLIB instances up to 200
# vertices.  Runs go limit by limit (`order: limit`): a study stopped part-way has every solver
# up to some limit, and a rerun resumes it.  Wall time on the 2-core build machine, 1 worker:
# about 4 h of anytime solves (4 solvers that use their whole limit x 18.9 s per instance x 178
# instances, alns stopping early on its own rule), then exact (up to 600 s on each of the few
# instances it cannot prove fast) and the neural points (sampling 256 x8 takes about 7 s per
# instance at n = 100 and 60 s at n = 200); `gtspbench time-to-quality` states the estimate
# from the stored runs.
families: [paper, gtsplib]
instances: 0-9
gtsplib: {max_vertices: 200, symmetric: true}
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
  - {name: exact, budget: {time_limit: 600}}
  - {name: mmfl, label: "mmfl:greedy-x1", options: {mode: greedy, augment: 1, threads: 1}}
  - {name: mmfl, label: "mmfl:greedy-x8", options: {mode: greedy, augment: 8, threads: 1}}
  - {name: mmfl, label: "mmfl:sample16-x8", options: {mode: sample, samples: 16, augment: 8, threads: 1}}
  - {name: mmfl, label: "mmfl:sample64-x8", options: {mode: sample, samples: 64, augment: 8, threads: 1}}
  - {name: mmfl, label: "mmfl:sample256-x8", options: {mode: sample, samples: 256, augment: 8, threads: 1}}
reports: [time-to-quality]  # committed (`gtspbench rebuild`): results/time-to-quality/
sections: {time-to-quality: readme.md}
