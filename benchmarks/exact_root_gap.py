"""Where does `exact`'s root gap live?  A diagnosis, not a sweep.

For each instance: the converged root LP (bound and fractional y), then the same LP with the
cluster order fixed to that of the start tour (every edge between clusters that are not
neighbours in that order removed), and at the root point the most violated blossom of the
cluster graph, by an exact separation (a small HiGHS MIP over the clusters).  With the order
fixed, the LP is integral at the tour's cost on every family tried, so the gap is in the
order; the blossom column says whether cluster-level combs can close it:

- GTSPLIB (clusters are regions): 31pr152's root point (exact 4) violates a blossom by 1.0;
- random membership (n200-m40): the least blossom left-hand side is above 1 (none violated).

    PYTHONPATH=. python benchmarks/exact_root_gap.py --instances gtsplib:31pr152,n200-m40:8
    PYTHONPATH=. python benchmarks/exact_root_gap.py --instances gtsplib:31pr152 --no-blossoms

Symmetric instances only (the directed formulation has no such tree to reuse).  Gaps are to the
start tour's cost (exact's own heuristic).
"""

from __future__ import annotations

import argparse

import highspy
import numpy as np

from gtspbench.instance import Instance
from gtspbench.instances.collections import load_collection
from solvers.exact.blossoms import cluster_load
from solvers.exact.branch_and_cut import BranchAndCut, Settings
from solvers.exact.maxflow import SUPPORT_EPS
from solvers.exact.upper_bound import heuristic_tour


def load(spec: str) -> Instance:
    family, which = spec.split(":")
    return load_collection(family, which)[0]


def fix_order(bc: BranchAndCut, tour: np.ndarray) -> None:
    """Remove every edge between clusters that are not neighbours in ``tour``'s order."""
    c = bc.instance.cluster_of
    order = c[tour]
    neighbours = np.zeros((bc.instance.m, bc.instance.m), dtype=bool)
    neighbours[order, np.roll(order, -1)] = True
    neighbours |= neighbours.T
    allowed = neighbours[c[bc.eu], c[bc.ev]]
    bc._activate(np.flatnonzero(allowed))
    bc.eliminated[~allowed & ~bc.model.active] = True
    cols = np.flatnonzero(~allowed & bc.model.active)
    bc.model.set_bounds(cols, np.zeros(cols.size), np.zeros(cols.size))
    bc.fixed[cols] = True
    bc._refresh_alive()


def least_blossom_lhs(z: np.ndarray) -> float:
    """min over handles H and odd tooth sets T of z(delta(H) minus T) + sum_T (1 - z_t), by a MIP;
    below 1 means a violated blossom."""
    m = z.shape[0]
    iu, iv = np.triu_indices(m, 1)
    support = np.flatnonzero(z[iu, iv] > 1e-6)
    load = z[iu, iv][support]
    k = support.size
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", 60.0)
    inf = highspy.kHighsInf
    # columns: handle h_i (m), crossing c_e (k), tooth t_e (k), half the odd count q
    n_cols = m + 2 * k + 1
    h.addVars(n_cols, np.zeros(n_cols), np.concatenate([np.ones(m + 2 * k), [m]]))
    h.changeColsCost(n_cols, np.arange(n_cols, dtype=np.int32), np.concatenate([np.zeros(m), load, 1 - 2 * load, [0]]))
    h.changeColsIntegrality(n_cols, np.arange(n_cols, dtype=np.int32), np.full(n_cols, highspy.HighsVarType.kInteger))

    def row(lo: float, up: float, cols: list[int], vals: list[float]) -> None:
        h.addRow(lo, up, len(cols), np.array(cols, dtype=np.int32), np.array(vals))

    for j, e in enumerate(support):
        a, b, ce, te = int(iu[e]), int(iv[e]), m + j, m + k + j
        row(0, inf, [ce, a, b], [1, -1, 1])  # c_e >= |h_a - h_b|
        row(0, inf, [ce, a, b], [1, 1, -1])
        row(0, inf, [ce, te], [1, -1])  # a tooth crosses the handle
        row(-inf, 0, [te, a, b], [1, -1, -1])
        row(-inf, 2, [te, a, b], [1, 1, 1])
    row(1, 1, [m + k + j for j in range(k)] + [n_cols - 1], [1.0] * k + [-2.0])  # |T| = 2q + 1
    row(1, m - 1, list(range(m)), [1.0] * m)  # a proper handle
    h.run()
    return float(h.getInfo().objective_function_value)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", default="gtsplib:31pr152,n200-m40:8")
    ap.add_argument("--no-blossoms", action="store_true", help="exact's root without its blossom rows")
    args = ap.parse_args()
    print("| instance | start tour | root bound | root gap % | fractional y | order fixed: bound | least blossom lhs |")
    print("|---|---|---|---|---|---|---|")
    for spec in args.instances.split(","):
        inst = load(spec)
        tour, cost = heuristic_tour(inst, starts=4)
        settings = Settings(stall_rounds=30, cluster_blossoms=0 if args.no_blossoms else 1)
        bc = BranchAndCut(inst, tour, settings)
        point, bound, _ = bc.cut_loop(at_root=True)
        assert point is not None
        x, y = point.values[: bc.n_edges], point.values[bc.n_edges :]
        support = np.flatnonzero(x > SUPPORT_EPS)
        z = cluster_load(inst.cluster_of, bc.eu[support], bc.ev[support], x[support])
        fractional = int(np.sum((y > 1e-6) & (y < 1 - 1e-6)))
        fixed = BranchAndCut(inst, tour, settings)
        fix_order(fixed, tour)
        _, fixed_bound, _ = fixed.cut_loop(at_root=True)
        print(
            f"| {inst.name} | {cost:.6g} | {bound:.6g} | {100 * (cost - bound) / cost:.3f} | "
            f"{fractional} of {int(np.sum(y > 1e-6))} | {fixed_bound:.6g} | {least_blossom_lhs(z):.3f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
