families: [n20-m4]
instances: 0
solvers:
  - name: lkh
    options: {max_candidates: "5\nOUTPUT_TOUR_FILE = /tmp/x_$.tour"}
