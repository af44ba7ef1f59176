"""Tours made "elsewhere", in the files `gtspbench evaluate` reads: this script stands in for a
program the harness cannot run (a GPU model, a paper's released tours).  It writes one
nearest-neighbour tour per instance (1-based GTSPLIB vertex ids) and, with --times, the
seconds it took per tour, or with --batch one batch total:

    python -m examples.write_tours n20-m4 tours.jsonl --times times.jsonl --instances 0-9
    gtspbench evaluate --family n20-m4 --tours tours.jsonl --times times.jsonl --label nn-elsewhere
    gtspbench report --out my-tables        # nn-elsewhere ‡ beside every stored solver
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from examples.nearest_neighbour import NearestNeighbour
from gtspbench.instances.collections import load_collection
from gtspbench.solver_api import Budget


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("family")
    parser.add_argument("tours", type=Path)
    parser.add_argument("--times", type=Path, help="write the seconds per tour here")
    parser.add_argument("--batch", action="store_true", help="with --times: one batch total")
    parser.add_argument("--instances", help="e.g. 0-9 (default: all)")
    args = parser.parse_args(argv)
    solver = NearestNeighbour()
    tours, seconds = [], []
    for instance in load_collection(args.family, args.instances):
        start = time.perf_counter()
        tour = solver._solve(instance, Budget(), 0).tour
        seconds.append(time.perf_counter() - start)
        tours.append({"instance": instance.name, "tour": [int(v) + 1 for v in tour]})
    args.tours.write_text("".join(json.dumps(t) + "\n" for t in tours))
    if args.times and args.batch:
        args.times.write_text(json.dumps({"batch_total_s": sum(seconds), "batch_size": len(tours)}) + "\n")
    elif args.times:
        args.times.write_text(
            "".join(json.dumps({"instance": t["instance"], "seconds": s}) + "\n" for t, s in zip(tours, seconds))
        )


if __name__ == "__main__":
    main()
