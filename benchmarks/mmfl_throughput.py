"""Training throughput of MMFL (instances per CPU second and per wall second of one REINFORCE
step: sampled multi-start rollouts, loss, backward, Adam), per training size, for this tree and
optionally a baseline tree, interleaved (A, B, A, B ...) so that machine load hits both alike.

    git worktree add --detach /tmp/mmfl-before <old commit>
    nice .venv/bin/python benchmarks/mmfl_throughput.py --baseline /tmp/mmfl-before

Each measurement is a fresh child process (``--worker``) with that tree first on its path: a
model with seed 0, ``--warmup`` untimed steps, then ``--steps`` timed steps on batches drawn from
one seeded generator.  Prints one line per measurement, then the medians per size and tree, and
the load average before and after.  Not a test: numbers depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent


def worker(args: argparse.Namespace) -> int:
    """One measurement in this process: print a JSON line."""
    import torch

    from solvers.mmfl.model import MMFLModel, ModelConfig
    from solvers.mmfl.problem import random_scale_batch
    from solvers.mmfl.train import train_step

    torch.set_num_threads(args.threads)
    n, m = (int(t[1:]) for t in args.size.split("-"))
    torch.manual_seed(0)
    model = MMFLModel(ModelConfig(variant=args.variant))
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    gen = torch.Generator().manual_seed(0)
    batches = [random_scale_batch(args.batch_size, n, m, gen) for _ in range(args.warmup + args.steps)]
    for b in batches[: args.warmup]:
        train_step(model, opt, b, gen, 1.0)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    for b in batches[args.warmup :]:
        train_step(model, opt, b, gen, 1.0)
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    done = args.steps * args.batch_size
    print(
        json.dumps(
            {
                "size": args.size,
                "cpu_s": cpu,
                "wall_s": wall,
                "inst_per_cpu_s": done / cpu,
                "inst_per_wall_s": done / wall,
            }
        )
    )
    return 0


def measure(tree: Path, size: str, args: argparse.Namespace) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS=str(args.threads))
    cmd = [
        sys.executable,
        str(Path(__file__).resolve()),
        "--worker",
        "--size",
        size,
        "--batch-size",
        str(args.batch_size),
        "--steps",
        str(args.steps),
        "--warmup",
        str(args.warmup),
        "--threads",
        str(args.threads),
        "--variant",
        args.variant,
    ]
    out = subprocess.run(cmd, env=env, cwd=tree, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="n20-m4,n50-m10,n100-m20")
    ap.add_argument("--baseline", type=Path, default=None, help="a tree with the old code")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--variant", default="mmfl")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--size", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        return worker(args)
    trees = {"new": HERE}
    if args.baseline is not None:
        trees = {"old": args.baseline.resolve(), "new": HERE}
    print(f"load before: {os.getloadavg()}", flush=True)
    got: dict[tuple[str, str], list[dict]] = {}
    for r in range(args.rounds):
        for size in args.sizes.split(","):
            for name, tree in trees.items():
                res = measure(tree, size, args)
                got.setdefault((size, name), []).append(res)
                print(
                    f"round {r} {size} {name}: {res['inst_per_cpu_s']:.1f} inst/cpu-s "
                    f"{res['inst_per_wall_s']:.1f} inst/wall-s",
                    flush=True,
                )
    print(f"load after: {os.getloadavg()}")
    print(
        f"medians over {args.rounds} rounds, batch {args.batch_size}, {args.threads} thread(s), variant {args.variant}:"
    )
    for size in args.sizes.split(","):
        line = [f"{size}:"]
        for name in trees:
            rs = got[(size, name)]
            line.append(
                f"{name} {statistics.median(r['inst_per_cpu_s'] for r in rs):.1f} inst/cpu-s "
                f"({statistics.median(r['inst_per_wall_s'] for r in rs):.1f} /wall-s)"
            )
        if len(trees) == 2:
            o, n = (statistics.median(r["inst_per_cpu_s"] for r in got[(size, k)]) for k in ("old", "new"))
            line.append(f"x{n / o:.2f}")
        print("  ".join(line))
    return 0


if __name__ == "__main__":
    sys.exit(main())
