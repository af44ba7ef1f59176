# alns beside external GTSP programs, as rows of the same study (issue 20): the 12 GTSPLIB
# instances from 31pr152 to 207si1032, seeds 1-3, each solver in its default mode and with its
# own stopping rule (the time limit is only GLNS's default max_time, a safety net; memetic gets
# no limit, since with one it would use the whole budget: GK's rule ends its run).
# Runs go instance by instance (`order: instance`): each (instance, seed) on every solver in
# turn, so the machine's drift over the study is shared; run it with one worker (the default)
# for CPU times that a neighbour's work does not inflate.
# An external program is named by an environment variable; when it is unset or names no
# program, its row is skipped with a notice. How to build them: README, "External GTSP
# programs as rows".
#   GLNS_CPP=/opt/glns-cpp/build/glns gtspbench run --config gtspbench/configs/glns-compare.yaml
families: [gtsplib]
gtsplib:
  instances: 31pr152,40d198,45tsp225,53gil262,60pr299,64lin318,80rd400,89pcb442,107att532,131p654,157rat783,207si1032
solvers:
  - alns
  - {name: memetic, budget: {}}
  - name: command
    label: glns-cpp
    options:
      run: "$GLNS_CPP {instance} -mode=default -max_time={time_limit} -seed={seed} -verbose=0 -output={tour}"
  - name: command
    label: glns-jl
    options:
      run: "$GLNS_JL {instance} -mode=default -max_time={time_limit} -seed={seed} -verbose=0 -output={tour}"
  - name: command
    label: glkh
    options:
      run: "$GLKH_RUN {instance} {tour} {time_limit} {seed}"
seeds: [1, 2, 3]
order: instance
budget: {time_limit: 360}
reports: [tables]  # committed (`gtspbench rebuild`)
