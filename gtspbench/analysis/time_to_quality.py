"""Time-to-quality metrics: every solver on one time axis, from runs with gaps and a ``kind``.

No I/O and no solver or paper knowledge: a run's ``kind`` (:data:`KINDS`) says how it enters
the metrics, and is derived from its stored solver kind and how its times were obtained by
:func:`run_kinds`.  An *anytime* solver ran once per wall-clock limit and recorded its
improvement trajectory (time and cost of every new best tour, metadata ``trajectory``,
:mod:`solvers.anytime`); a *neural* setting (a solver that takes no time limit: one pass)
ran once, a point on the time axis at its measured wall time; an *exact* solver gives the time
to proof; an *external* row (tours made elsewhere, :mod:`gtspbench.run.external_tours`) is a
point at its declared time, never compared with measured times.  Which runs of a study count,
and the report itself: :mod:`gtspbench.publish.time_to_quality`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TypeVar, cast

import numpy as np
import pandas as pd

from gtspbench.analysis.statistics import mean_interval
from gtspbench.analysis.tables import stale_flags
from gtspbench.run.declared_times import declared
from gtspbench.solver_api import SolverKind, Status
from gtspbench.store import decoded_mapping as _meta

TARGETS = (1.0, 0.1, 0.0)  # gap targets in %; 0.0 = the reference itself
LIMIT_TOLERANCE, LIMIT_TOLERANCE_S = 0.05, 0.001  # the promise: done by t + max(1 ms, 5% t)
_REF_RTOL = 1e-9
ANYTIME, NEURAL, EXACT = SolverKind.ANYTIME.value, SolverKind.NEURAL.value, SolverKind.EXACT.value
EXTERNAL_KIND = "external"  # declared times: tours made elsewhere (`gtspbench evaluate`)
KINDS = (ANYTIME, NEURAL, EXACT, EXTERNAL_KIND)
CONSTRUCTION_MARK = "‡"  # a winner some of whose tours are only its construction
_Seconds = TypeVar("_Seconds", float, pd.Series)


def limit_bound(limit: _Seconds) -> _Seconds:
    """When a solve with wall-clock limit ``limit`` (seconds; a number or a Series) must have
    ended: the promise of every anytime solver, t + max(1 ms, 5% t)."""
    return limit + np.maximum(LIMIT_TOLERANCE_S, LIMIT_TOLERANCE * limit)


def run_kinds(runs: pd.DataFrame) -> pd.Series:
    """Per run, its :data:`KINDS`: *external* for tours whose times were declared rather than
    measured (:func:`gtspbench.run.declared_times.declared`); else its solver's stored kind
    (``solver_kind``, :class:`~gtspbench.solver_api.SolverKind`): *neural* (one pass, no time
    limit) and *exact* as stored, *anytime* for the rest (an external program the harness ran
    and timed under a limit is a search like any)."""
    stored = runs["solver_kind"]
    kind = np.where(stored == NEURAL, NEURAL, np.where(stored == EXACT, EXACT, ANYTIME))
    kind = np.where(declared(runs), EXTERNAL_KIND, kind)
    return pd.Series(kind, index=runs.index, dtype=object)


def curve(runs: pd.DataFrame) -> pd.DataFrame:
    """Per family, solver and limit: mean gap over the runs with a tour, tours, wall / limit,
    and how many of the runs are stale (the figures mark them)."""
    timed = runs[(runs["kind"] == ANYTIME) & runs["time_limit"].notna()].copy()
    timed["ratio"] = timed["wall_s"] / timed["time_limit"]
    # the same, less the time the worker was runnable but off a core (machine load)
    timed["net_ratio"] = (timed["wall_s"] - timed["run_queue_wait_s"].fillna(0.0)) / timed["time_limit"]
    timed["overhead_ms"] = 1000 * (timed["harness_wall_s"] - timed["wall_s"])
    bound = limit_bound(timed["time_limit"])
    timed["over"] = timed["wall_s"] > bound
    timed["net_over"] = timed["wall_s"] - timed["run_queue_wait_s"].fillna(0.0) > bound
    rows = []
    for (fam, solver, limit), g in timed.groupby(["family", "solver", "time_limit"]):
        ok = g[g["has_tour"]]
        ci = mean_interval(ok["gap"])
        rows.append(
            {
                "family": fam,
                "solver": solver,
                "limit_s": limit,
                # the limit in seconds of the reference machine (gtspbench.run.machine)
                "limit_ref_s": limit * g["speed_score"].median(),
                "runs": len(g),
                "stale": int(stale_flags(g).sum()),
                "tours": len(ok),
                "mean_gap": ci.mean,
                "gap_low": ci.low,
                "gap_high": ci.high,
                # tours that are the solver's construction; runs ended by its own rule
                "construction_tours": int(ok["construction"].sum()),
                "own_stop": int(g["own_stop"].sum()),
                "ratio_median": g["ratio"].median(),
                "ratio_max": g["ratio"].max(),
                "net_ratio_median": g["net_ratio"].median(),
                "net_ratio_max": g["net_ratio"].max(),
                # runs past the promised bound t + max(1 ms, 5% t)
                "over_bound": int(g["over"].sum()),
                "net_over_bound": int(g["net_over"].sum()),
                "harness_overhead_ms_median": g["overhead_ms"].median(),
                "run_queue_wait_ms_median": 1000 * g["run_queue_wait_s"].median(),
            }
        )
    return pd.DataFrame(
        rows,
        columns=[
            "family",
            "solver",
            "limit_s",
            "limit_ref_s",
            "runs",
            "stale",
            "tours",
            "mean_gap",
            "gap_low",
            "gap_high",
            "construction_tours",
            "own_stop",
            "ratio_median",
            "ratio_max",
            "net_ratio_median",
            "net_ratio_max",
            "over_bound",
            "net_over_bound",
            "harness_overhead_ms_median",
            "run_queue_wait_ms_median",
        ],
    )


POINT_COLUMNS = [
    "family",
    "solver",
    "runs",
    "stale",
    "tours",
    "wall_s_median",
    "net_s_median",
    "cpu_s_median",
    "wall_ref_s_median",
    "net_ref_s_median",
    "mean_gap",
    "gap_low",
    "gap_high",
    "device",
    "torch_threads",
]


def points(runs: pd.DataFrame, kind: str = NEURAL) -> pd.DataFrame:
    """The one-point rows of ``kind`` (neural settings; external rows at their declared
    times): per family, the median wall time and the mean gap."""
    chosen = runs[runs["kind"] == kind]
    rows = []
    for (fam, solver), g in chosen.groupby(["family", "solver"]):
        ok = g[g["has_tour"]]
        meta = _meta(g["metadata"].iloc[0])
        threads = _meta(g["environment"].iloc[0]).get("threads", {}).get("torch_threads")
        net = g["wall_s"] - g["run_queue_wait_s"].fillna(0.0)
        ci = mean_interval(ok["gap"])
        rows.append(
            {
                "family": fam,
                "solver": solver,
                "runs": len(g),
                "stale": int(stale_flags(g).sum()),
                "tours": len(ok),
                "wall_s_median": g["wall_s"].median(),
                # less the time the worker waited for a core: the setting's own time
                "net_s_median": net.median(),
                "cpu_s_median": g["cpu_s"].median(),
                "wall_ref_s_median": (g["wall_s"] * g["speed_score"]).median(),
                "net_ref_s_median": (net * g["speed_score"]).median(),
                "mean_gap": ci.mean,
                "gap_low": ci.low,
                "gap_high": ci.high,
                "device": meta.get("device"),
                "torch_threads": threads,
            }
        )
    return pd.DataFrame(rows, columns=POINT_COLUMNS)


def best_at_limit(cur: pd.DataFrame, pts: pd.DataFrame, planned: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per family and limit: the solver with the lowest mean gap among those with a tour on
    every instance (a neural setting competes where its median time, net of waiting for a
    core, fits the limit).  With ``planned`` (per family, limit and solver the runs a complete
    cell needs), a cell where some solver's runs at that limit are not all stored yet names no
    winner.  Each cell carries the winner's 95% bootstrap interval over instances and how many
    of its tours are only its construction."""
    rows = []
    for (fam, limit), g in cur.groupby(["family", "limit_s"]):
        if planned is not None:
            need = planned[(planned["family"] == fam) & np.isclose(planned["limit_s"], cast(float, limit))]
            have = g.set_index("solver")["runs"]
            done = sum(int(have.get(r.solver, 0)) >= r.planned for r in need.itertuples())
            if done < len(need):
                rows.append(
                    {
                        "family": fam,
                        "limit_s": limit,
                        **_NO_WINNER,
                        "best": f"(incomplete: {done} of {len(need)} solvers)",
                    }
                )
                continue
        cols = ["solver", "mean_gap", "gap_low", "gap_high", "construction_tours"]
        cand = g[g["tours"] == g["runs"]][cols]
        fit = pts[(pts["family"] == fam) & (pts["net_s_median"] <= limit) & (pts["tours"] == pts["runs"])]
        cand = pd.concat([cand, fit.assign(construction_tours=0)[cols]])
        if cand.empty:
            rows.append({"family": fam, "limit_s": limit, **_NO_WINNER, "best": "(none with every tour)"})
            continue
        cand = cand.sort_values(["mean_gap", "solver"])
        top = cand.iloc[0]
        gap = float(top["mean_gap"])
        tied = cand[np.isclose(cand["mean_gap"], gap, rtol=1e-9, atol=1e-9)]
        rows.append(
            {
                "family": fam,
                "limit_s": limit,
                "best": " = ".join(tied["solver"]),
                "gap": gap,
                "gap_low": float(top["gap_low"]),
                "gap_high": float(top["gap_high"]),
                # the tied winners' tours that are only their construction
                "construction_tours": int(tied["construction_tours"].sum()),
            }
        )
    return pd.DataFrame(rows, columns=["family", "limit_s", "best", "gap", "gap_low", "gap_high", "construction_tours"])


_NO_WINNER = {"gap": np.nan, "gap_low": np.nan, "gap_high": np.nan, "construction_tours": 0}


def _first_time(run: pd.Series, target: float) -> float:
    """When ``run`` first reached a gap <= target (%): its trajectory, else its end."""
    ref = run["ref"]
    bar = ref * (1 + target / 100) * (1 + _REF_RTOL)
    if isinstance(run["trajectory"], list) and run["trajectory"]:
        for t, c in run["trajectory"]:
            if c <= bar:
                return float(t)
        return np.inf
    return float(run["wall_s"]) if run["has_tour"] and run["cost"] <= bar else np.inf


def time_to_target(runs: pd.DataFrame) -> pd.DataFrame:
    """Per solver and family: the median over instances of the first time one run reached
    each target (inf: not reached on at least half the instances).  An anytime solver's run is
    its longest-limit one (its trajectory is then one search, not the best of many); a neural
    setting's its wall time if its tour reached the target; for an exact solver also the time
    to proof (its wall time on instances it proved optimal).  External rows are left out:
    their times are declared, not measured."""
    rows = []
    for (fam, solver), g in runs[runs["kind"] != EXTERNAL_KIND].groupby(["family", "solver"]):
        if g["time_limit"].notna().any() and (g["kind"] == ANYTIME).all():
            g = g[g["time_limit"] == g.groupby("instance")["time_limit"].transform("max")]
        row = {"family": fam, "solver": solver, "instances": g["instance"].nunique()}
        for target in TARGETS:
            per = g.apply(lambda r, t=target: _first_time(r, t), axis=1)
            row[f"t_{target:g}pct_s"] = per.groupby(g["instance"]).min().median()
        if (g["kind"] == EXACT).all():
            proved = g[g["status"] == Status.OPTIMAL.value].groupby("instance")["wall_s"].min()
            row["time_to_proof_s"] = proved.reindex(g["instance"].unique()).fillna(np.inf).median()
            row["proved"] = len(proved)
        rows.append(row)
    return pd.DataFrame(rows)


def primal_integral(trajectory: Iterable[tuple[float, float]] | None, ref: float, limit: float) -> float:
    """Berthold's primal integral over [0, limit] in seconds (p = 1 before the first tour)."""
    area, t_prev, p_prev = 0.0, 0.0, 1.0
    for t, c in trajectory or []:
        t = min(float(t), limit)
        area += p_prev * (t - t_prev)
        t_prev, p_prev = t, min(1.0, max(0.0, (c - ref) / max(c, ref)))
    return area + p_prev * (limit - t_prev)


def primal_integrals(runs: pd.DataFrame) -> pd.DataFrame:
    """Per family, anytime solver and limit: the mean primal integral, in seconds and as a
    mean primal gap (% of the limit)."""
    timed = runs[(runs["kind"] == ANYTIME) & runs["time_limit"].notna()].copy()
    timed["pi_s"] = [
        primal_integral(tr if has else None, ref, lim)
        for tr, has, ref, lim in zip(timed["trajectory"], timed["has_tour"], timed["ref"], timed["time_limit"])
    ]
    out = timed.groupby(["family", "solver", "time_limit"])["pi_s"].mean().reset_index()
    out["mean_primal_gap_pct"] = 100 * out["pi_s"] / out["time_limit"]
    return out.rename(columns={"time_limit": "limit_s", "pi_s": "primal_integral_s"})


def machines(runs: pd.DataFrame) -> pd.DataFrame:
    """Each machine's calibration (median over its runs): seconds and speed score.  External
    rows ran on no machine the harness knows, and are left out."""
    info = runs.loc[runs["kind"] != EXTERNAL_KIND, "machine"].map(_meta)
    frame = pd.DataFrame(
        {
            "host": info.map(lambda m: m.get("host")),
            "cpu": info.map(lambda m: m.get("cpu")),
            "calibration_s": pd.to_numeric(info.map(lambda m: m.get("calibration_s")), errors="coerce"),
            "speed_score": pd.to_numeric(info.map(lambda m: m.get("speed_score")), errors="coerce"),
        }
    )
    return (
        frame.groupby(["host", "cpu"], dropna=False)
        .agg(
            runs=("calibration_s", "size"),
            calibrated=("calibration_s", "count"),
            calibration_s=("calibration_s", "median"),
            speed_score=("speed_score", "median"),
        )
        .reset_index()
    )


def reference_means(runs: pd.DataFrame) -> pd.DataFrame:
    """Per family: the mean reference cost over the instances of ``runs`` (the instances every
    gap of the report is over), their count, first and last name, and how many are certified,
    so that a mean from elsewhere can be set beside a mean on the same instances."""
    per = runs.groupby(["family", "instance"])[["ref", "certified"]].first().reset_index()
    per = per[per["ref"].notna()].sort_values(["family", "instance"])
    return per.groupby("family").agg(
        mean_ref=("ref", "mean"),
        instances=("ref", "size"),
        certified=("certified", "sum"),
        first=("instance", "first"),
        last=("instance", "last"),
    )
