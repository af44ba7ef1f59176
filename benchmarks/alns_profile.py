"""Where the time of an ``alns`` iteration goes, per instance size (a profile, not a sweep).

For each instance: a default-mode search (seed 1) runs ``--warm`` iterations to reach a
realistic tour, then the same ``--iters`` iterations are timed twice from that state:
- as the solver runs them (:meth:`SearchState.advance`): CPU microseconds per iteration;
- by an instrumented copy of one iteration's steps (the same kernels, called in the same order
  as ``remove_insert`` and ``advance``) that reads the CPU's cycle counter between steps.
The breakdown is the instrumented run's share of cycles per step, scaled to the real run's
time per iteration.  Set-up (vertex-to-cluster distances) and JIT compilation are excluded
(the script warms up first).

    nice .venv/bin/python benchmarks/alns_profile.py
    nice .venv/bin/python benchmarks/alns_profile.py --instances 40d198,207si1032 --iters 3000
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from llvmlite import ir
from numba import njit
from numba.core import cgutils, types
from numba.extending import intrinsic

from gtspbench.instances.gtsplib import read_gtsplib
from solvers.alns import search as S
from solvers.alns.acceptance import accept
from solvers.alns.insertion import (
    CHEAPEST,
    cheapest_insertion,
    randpdf_insertion,
    shuffle_clusters,
)
from solvers.alns.localopt import improves, moveopt_random, opt_cycle, reopt
from solvers.alns.modes import parameters
from solvers.alns.removal import apply_removal
from solvers.alns.selection import below, roulette
from solvers.kernels import tour_length

INSTANCES = "31pr152,40d198,45tsp225,53gil262,60pr299,64lin318,80rd400,89pcb442,107att532,131p654,157rat783,207si1032"
GTSPLIB_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "gtsplib"
STEPS = (
    "rotate",
    "remove:worst",
    "remove:distance",
    "remove:segment",
    "shuffle",
    "insert:randpdf",
    "insert:cheapest",
    "reopt",
    "moveopt_random",
    "tour_length",
    "accept+copy",
    "improve:opt_cycle",
    "other",
)
ROTATE, R_WORST, R_DIST, R_SEG, SHUFFLE, I_PDF, I_CHEAP, REOPT, MOVEOPT, LENGTH, ACCEPT, IMPROVE, OTHER = range(
    len(STEPS)
)


@intrinsic
def cycles(typingctx):
    """The CPU's cycle counter (llvm.readcyclecounter: rdtsc on x86)."""

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.readcyclecounter")
        return builder.call(fn, [])

    return types.int64(), codegen


@njit
def profiled_iterations(rng, n, clock, calls, progress, ops, problem, work):
    """``n`` in-trial iterations of :func:`solvers.alns.search.advance` (steps of
    ``remove_insert`` inlined), each step's cycles added to ``clock[step]``."""
    ist, fst, ip, fp, tours = progress
    kinds, values, offsets, weights = ops.kinds, ops.values, ops.offsets, ops.weights
    costs, cluster_of, ptr, verts, from_set, to_set, near_set = problem
    iwork, fwork, opt_iwork, opt_fwork = work
    m = tours.shape[1]
    cur, best, trial = tours[S.CURRENT], tours[S.BEST_T], tours[S.TRIAL]
    fast = ip[S.Q_FAST] == 1
    for _ in range(n):
        t0 = cycles()
        shift = below(rng, m)
        trial[: m - shift] = cur[shift:]
        trial[m - shift :] = cur[:shift]
        num = ip[S.Q_MIN_REM] + below(rng, ip[S.Q_MAX_REM] - ip[S.Q_MIN_REM] + 1)
        w = weights[ist[S.PHASE]]
        removed = iwork[S.REMOVED]
        rem = roulette(rng, w, offsets[0], offsets[1])
        t1 = cycles()
        clock[ROTATE] += t1 - t0
        k = apply_removal(
            rng,
            kinds[rem],
            values[rem],
            trial,
            m,
            num,
            costs,
            cluster_of,
            removed,
            fwork[S.FBUF],
            iwork[S.REMOVED_V],
            fwork[S.SCRATCH],
        )
        t2 = cycles()
        slot = R_WORST + kinds[rem]
        clock[slot] += t2 - t1
        calls[slot] += 1
        shuffle_clusters(rng, verts, ptr, removed, num)
        ins = roulette(rng, w, offsets[1], offsets[2])
        noi = roulette(rng, w, offsets[2], offsets[3])
        t3 = cycles()
        clock[SHUFFLE] += t3 - t2
        if kinds[ins] == CHEAPEST:
            cheapest_insertion(
                rng,
                trial,
                k,
                removed,
                num,
                costs,
                ptr,
                verts,
                from_set,
                to_set,
                fwork[S.CH_COST],
                iwork[S.CH_V],
                iwork[S.CH_TAIL],
                fwork[S.EDGES],
            )
            slot = I_CHEAP
        else:
            randpdf_insertion(
                rng,
                trial,
                k,
                removed,
                num,
                values[ins],
                values[noi],
                costs,
                ptr,
                verts,
                from_set,
                to_set,
                near_set,
                fwork[S.FBUF],
                fwork[S.EDGES],
                fwork[S.SCRATCH],
            )
            slot = I_PDF
        t4 = cycles()
        clock[slot] += t4 - t3
        calls[slot] += 1
        if rng.random() < fp[S.P_REOPT]:  # opt_cycle(partial=True), step by step
            cost = tour_length(trial, m, costs)
            t5 = cycles()
            reopt(trial, m, costs, cluster_of, ptr, verts, opt_iwork, opt_fwork)
            t6 = cycles()
            cost = tour_length(trial, m, costs)
            t7 = cycles()
            moveopt_random(
                rng, trial, m, ip[S.Q_MAX_REM], costs, cluster_of, ptr, verts, from_set, to_set, opt_iwork, opt_fwork
            )
            t8 = cycles()
            cost = tour_length(trial, m, costs)
            t9 = cycles()
            clock[REOPT] += t6 - t5
            clock[MOVEOPT] += t8 - t7
            clock[LENGTH] += (t5 - t4) + (t7 - t6) + (t9 - t8)
            calls[REOPT] += 1
            calls[MOVEOPT] += 1
        else:
            cost = tour_length(trial, m, costs)
            t9 = cycles()
            clock[LENGTH] += t9 - t4
        current = fst[S.CUR]
        score = 100.0 * max(current - cost, 0.0) / current if current > 0.0 else 0.0
        if accept(rng, cost, fst[S.CUR], fst[S.TEMP], fp[S.P_ACCEPT]):
            cur[:] = trial
            fst[S.CUR] = cost
        t10 = cycles()
        clock[ACCEPT] += t10 - t9
        if improves(fst[S.CUR], fst[S.BEST]):
            fst[S.CUR] = opt_cycle(
                rng,
                cur,
                m,
                False,
                fast,
                ip[S.Q_MAX_REM],
                costs,
                cluster_of,
                ptr,
                verts,
                from_set,
                to_set,
                opt_iwork,
                opt_fwork,
            )
            best[:] = cur
            fst[S.BEST] = fst[S.CUR]
            calls[IMPROVE] += 1
        fst[S.TEMP] *= fst[S.COOL]
        t11 = cycles()
        clock[IMPROVE] += t11 - t10
        clock[OTHER] += score * 0.0  # keeps ``score`` computed, as in the solver
    return 0


def _arrays(state: S.SearchState) -> dict[str, np.ndarray]:
    groups = (state.progress, state.operators, state.problem, state.work)
    return {name: array for group in groups for name, array in group._asdict().items()}


def snapshot(state: S.SearchState) -> dict[str, np.ndarray]:
    """The state's mutable arrays (the instance's own arrays are read-only and never change)."""
    return {k: v.copy() for k, v in _arrays(state).items() if v.flags.writeable}


def restore(state: S.SearchState, saved: dict[str, np.ndarray], seed: int) -> None:
    arrays = _arrays(state)
    for k, v in saved.items():
        arrays[k][...] = v
    state.rng = S.make_rng(seed)


def in_trial_state(path: Path, warm: int) -> S.SearchState:
    instance = read_gtsplib(path)
    state = S.SearchState(instance, parameters("default", instance.m), 1)
    while state.iterations < warm and not state.converged:
        state.advance(min(500, warm - state.iterations))
    return state


def profile(path: Path, warm: int, iters: int) -> dict[str, object]:
    state = in_trial_state(path, warm)
    saved = snapshot(state)
    clock = np.zeros(len(STEPS), dtype=np.int64)
    calls = np.zeros(len(STEPS), dtype=np.int64)
    fastest = np.full(len(STEPS), np.iinfo(np.int64).max)
    # the instrumented loop (reseeded identically), then the solver's own loop; three times,
    # keeping the fastest of each and of each step (the machine is shared: the cycle counter
    # also counts time spent descheduled)
    real, instrumented = np.inf, np.inf
    for _ in range(3):
        restore(state, saved, 12345)
        clock[:] = 0
        calls[:] = 0
        c0 = time.process_time()
        profiled_iterations(state.rng, iters, clock, calls, state.progress, state.operators, state.problem, state.work)
        instrumented = min(instrumented, time.process_time() - c0)
        fastest = np.minimum(fastest, clock)
        restore(state, saved, 12345)
        c0 = time.process_time()
        done = 0
        while done < iters and not state.converged:
            done += state.advance(iters - done)
        real = min(real, (time.process_time() - c0) / max(done, 1))
    shares = fastest / fastest.sum()
    return {
        "instance": path.stem,
        "m": state.progress.tours.shape[1],
        "n": state.problem.costs.shape[0],
        "us_per_iter": 1e6 * real,
        "instrumented_us": 1e6 * instrumented / iters,
        "shares": shares,
        "calls": calls / iters,
    }


def warm_up(paths: list[Path]) -> None:
    small = min(paths, key=lambda p: p.stat().st_size)
    profile(small, 50, 50)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", default=INSTANCES, help="comma-separated GTSPLIB stems")
    ap.add_argument("--dir", default=str(GTSPLIB_DIR), help="folder of the .gtsp files")
    ap.add_argument("--warm", type=int, default=2000, help="iterations before timing")
    ap.add_argument("--iters", type=int, default=2000, help="iterations timed")
    args = ap.parse_args()
    paths = [Path(args.dir) / f"{stem}.gtsp" for stem in args.instances.split(",")]
    warm_up(paths)
    cols = [s for s in STEPS if s != "other"]
    print(
        "us/iter: CPU microseconds per iteration as the solver runs it; instr: the same, "
        "instrumented; then each step's % of the cycles (remove:*, insert:* by operator)"
    )
    print(
        f"{'instance':11s} {'m':>4s} {'n':>5s} {'us/iter':>8s} {'instr':>7s} "
        + " ".join(f"{c.split(':')[-1][:8]:>8s}" for c in cols)
    )
    for path in paths:
        r = profile(path, args.warm, args.iters)
        print(
            f"{r['instance']:11s} {r['m']:4d} {r['n']:5d} {r['us_per_iter']:8.1f} "
            f"{r['instrumented_us']:7.1f} " + " ".join(f"{100 * r['shares'][STEPS.index(c)]:7.1f}%" for c in cols),
            flush=True,
        )


if __name__ == "__main__":
    main()
