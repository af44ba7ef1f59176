#!/usr/bin/env python3
"""An external GTSP program in ten lines (any language works the same way): it reads the
GTSPLIB file gtspbench writes and writes a tour, the first vertex of every set in set order.

    gtspbench run --family n20-m4 --instances 0-9 \
        --solvers 'command:run=python3 examples/first_vertex.py {instance} {tour}'
"""

import sys

instance, tour = sys.argv[1], sys.argv[2]
sets = []
with open(instance) as fh:
    text = fh.read()
for line in text.split("GTSP_SET_SECTION")[1].splitlines()[1:]:
    if not line.split() or not line.split()[0].isdigit():
        break  # the next section
    sets.append(line.split())  # set id, its vertices, -1
with open(tour, "w") as out:
    out.write("TOUR_SECTION\n" + "\n".join(s[1] for s in sets) + "\n-1\nEOF\n")
