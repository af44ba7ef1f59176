"""Time to quality: every solver on one time axis, from the store (`gtspbench time-to-quality`).

The question a robot planner asks: *under my latency budget, which solver gives the shortest
tour?*  Each anytime solver ran once per wall-clock limit (it plans its search by the limit) and
recorded its improvement trajectory (time and cost of every new best tour, metadata
``trajectory``, :mod:`solvers.anytime`); each neural decode setting ran once, a point on the time
axis at its measured wall time (everything from instance to tour, one instance at a time);
``exact`` gives the time to proof.  Written to ``results/time-to-quality/``:

- ``curve.csv``: per family, solver and limit: mean gap with its 95% bootstrap interval over
  instances, tours, the tours that are only the solver's construction
  (:mod:`gtspbench.analysis.run_metadata`), the runs that stopped on its own rule, (wall used / limit) median and
  maximum, the harness's overhead beside it (``harness_wall_s - wall_s``: result pickling and IPC)
  and the time the worker waited for a core (machine load, ``run_queue_wait_s``);
- ``best_at_limit.csv``: the best solver, its mean gap and interval at each limit, per family
  (a neural setting competes at a limit when its median time fits it), and its construction tours;
- ``time_to_target.csv``: per solver and family, the median over instances of the first time a
  run reached 1 %, 0.1 % and the reference (an anytime solver's longest-limit run's trajectory);
- ``primal_integral.csv``: per solver, family and limit, the mean primal integral (Berthold's
  primal gap p(t) = 1 before the first tour, then (c - ref) / max(c, ref), integrated over
  [0, limit]; in seconds, and divided by the limit, as a mean primal gap in %);
- ``machines.csv``: each machine's single-thread calibration (:mod:`gtspbench.run.machine`), so that
  times can be normalised to the reference machine (``speed_score`` x seconds);
- ``gap_vs_time_<family>.png`` (log x, one line and bootstrap band per anytime solver, hollow
  where most tours are constructions, neural settings as points with intervals, the paper's MMFL
  as a star at its mean Obj relative to our mean reference on the same instances, at its GPU
  time per instance; notes for untried limits and own stopping rules) and ``profile.png``
  (performance profiles, one per limit, over the solvers run at it);
- ``ANSWER.md``: generated sentences: at MMFL's own measured time per instance (a latency) and at
  the paper's ~4 ms (a throughput), the best classical solver's gap per family beside our MMFL's
  and the paper's MMFL's, times also normalised by the machine calibration.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from gtspbench.analysis.references import TOUR_STATUSES, references, with_gaps
from gtspbench.analysis.reports import stale_notes
from gtspbench.analysis.run_metadata import construction_only, own_stop
from gtspbench.analysis.run_metadata import parse as _meta
from gtspbench.analysis.selection import current_runs, sweep_pairs
from gtspbench.analysis.statistics import CONFIDENCE, mean_interval
from gtspbench.paper.cells import paper_tables
from gtspbench.publish import figures

TARGETS = (1.0, 0.1, 0.0)  # gap targets in %; 0.0 = the reference itself
NEURAL = ("mmfl", "mmfl-nofusion", "pomo")
LIMIT_TOLERANCE, LIMIT_TOLERANCE_S = 0.05, 0.001  # the promise: done by t + max(1 ms, 5% t)
MMFL_POINT = "mmfl:greedy-x8"  # the paper's inference setting: greedy, x8 augmentation
PAPER_INSTANCES = 30  # the paper's Time is per dataset of 30 instances
_REF_RTOL = 1e-9


def limit_bound(limit):
    """When a solve with wall-clock limit ``limit`` (seconds; a number or an array) must have
    ended: the promise of every anytime solver, t + max(1 ms, 5% t)."""
    return limit + np.maximum(LIMIT_TOLERANCE_S, LIMIT_TOLERANCE * limit)


def study_runs(runs: pd.DataFrame, sweep) -> pd.DataFrame:
    """The sweep's runs (each solver's current configuration) with gaps to the references of
    all ``runs``, plus every stored ``exact`` run on the same instances (time to proof)."""
    if runs.empty:
        return runs
    refs = references(runs)
    pairs = sweep_pairs(sweep)
    names = {(i.family, i.name) for i in sweep.instances}
    on_instances = [(f, i) in names for f, i in zip(runs["family"], runs["instance"])]
    chosen = [(s, b) in pairs for s, b in zip(runs["solver"], runs["budget"])]
    exact = (runs["solver_name"] == "exact").to_numpy()
    keep = np.asarray(on_instances) & (np.asarray(chosen) | exact)
    out = with_gaps(current_runs(runs[keep]), refs)
    meta = out["metadata"].map(_meta)
    out["trajectory"] = meta.map(lambda m: m.get("trajectory"))
    out["harness_wall_s"] = meta.map(lambda m: m.get("harness_wall_s", np.nan)).astype(float)
    out["run_queue_wait_s"] = meta.map(lambda m: m.get("run_queue_wait_s", np.nan)).astype(float)
    out["speed_score"] = pd.to_numeric(out["machine"].map(_meta).map(lambda m: m.get("speed_score")), errors="coerce")
    out["has_tour"] = out["status"].isin(TOUR_STATUSES) & out["cost"].notna()
    # the tour is the solver's construction, no search's (marked in tables, hollow in figures)
    out["construction"] = out["has_tour"] & meta.map(construction_only).astype(bool)
    out["own_stop"] = meta.map(own_stop).astype(bool)
    out["kind"] = np.where(
        out["solver_name"].isin(NEURAL), "neural", np.where(out["solver_name"] == "exact", "exact", "anytime")
    )
    return out


def curve(runs: pd.DataFrame) -> pd.DataFrame:
    """Per family, solver and limit: mean gap over the runs with a tour, tours, wall / limit."""
    timed = runs[(runs["kind"] == "anytime") & runs["time_limit"].notna()].copy()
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


def points(runs: pd.DataFrame) -> pd.DataFrame:
    """Neural decode settings: per family, the median wall time and the mean gap."""
    neural = runs[runs["kind"] == "neural"]
    rows = []
    for (fam, solver), g in neural.groupby(["family", "solver"]):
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
    return pd.DataFrame(
        rows,
        columns=[
            "family",
            "solver",
            "runs",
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
        ],
    )


def planned_runs(sweep) -> pd.DataFrame:
    """The sweep's timed runs per family, limit and solver (what a complete cell needs)."""
    rows = [
        (inst.family, bspec.time_limit, spec.label)
        for spec, inst, _, bspec in sweep.tasks()
        if bspec.time_limit is not None
    ]
    frame = pd.DataFrame(rows, columns=["family", "limit_s", "solver"])
    return frame.groupby(["family", "limit_s", "solver"]).size().rename("planned").reset_index()


def best_at_limit(cur: pd.DataFrame, pts: pd.DataFrame, planned: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per family and limit: the solver with the lowest mean gap among those with a tour on
    every instance (a neural setting competes where its median time, net of waiting for a
    core, fits the limit).  With ``planned`` (:func:`planned_runs`), a cell where some
    solver's runs at that limit are not all stored yet names no winner.  Each cell carries the
    winner's 95% bootstrap interval over instances and how many of its tours are only its
    construction."""
    rows = []
    for (fam, limit), g in cur.groupby(["family", "limit_s"]):
        if planned is not None:
            need = planned[(planned["family"] == fam) & np.isclose(planned["limit_s"], limit)]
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
    setting's its wall time if its tour reached the target; for ``exact`` also the time to
    proof (its wall time on instances it proved optimal)."""
    rows = []
    for (fam, solver), g in runs.groupby(["family", "solver"]):
        if g["time_limit"].notna().any() and (g["kind"] == "anytime").all():
            g = g[g["time_limit"] == g.groupby("instance")["time_limit"].transform("max")]
        row = {"family": fam, "solver": solver, "instances": g["instance"].nunique()}
        for target in TARGETS:
            per = g.apply(lambda r, t=target: _first_time(r, t), axis=1)
            row[f"t_{target:g}pct_s"] = per.groupby(g["instance"]).min().median()
        if (g["solver_name"] == "exact").all():
            proved = g[g["status"] == "optimal"].groupby("instance")["wall_s"].min()
            row["time_to_proof_s"] = proved.reindex(g["instance"].unique()).fillna(np.inf).median()
            row["proved"] = len(proved)
        rows.append(row)
    return pd.DataFrame(rows)


def primal_integral(trajectory, ref: float, limit: float) -> float:
    """Berthold's primal integral over [0, limit] in seconds (p = 1 before the first tour)."""
    area, t_prev, p_prev = 0.0, 0.0, 1.0
    for t, c in trajectory or []:
        t = min(float(t), limit)
        area += p_prev * (t - t_prev)
        t_prev, p_prev = t, min(1.0, max(0.0, (c - ref) / max(c, ref)))
    return area + p_prev * (limit - t_prev)


def primal_integrals(runs: pd.DataFrame) -> pd.DataFrame:
    timed = runs[(runs["kind"] == "anytime") & runs["time_limit"].notna()].copy()
    timed["pi_s"] = [
        primal_integral(tr if has else None, ref, lim)
        for tr, has, ref, lim in zip(timed["trajectory"], timed["has_tour"], timed["ref"], timed["time_limit"])
    ]
    out = timed.groupby(["family", "solver", "time_limit"])["pi_s"].mean().reset_index()
    out["mean_primal_gap_pct"] = 100 * out["pi_s"] / out["time_limit"]
    return out.rename(columns={"time_limit": "limit_s", "pi_s": "primal_integral_s"})


def machines(runs: pd.DataFrame) -> pd.DataFrame:
    """Each machine's calibration (median over its runs): seconds and speed score."""
    info = runs["machine"].map(_meta)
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


def paper_mmfl() -> pd.DataFrame:
    """The paper's MMFL per family: its mean Obj, its gap (to the best row of its table) and
    its time per instance (its Time over 30 instances, RTX 4080 Laptop GPU)."""
    try:
        paper = paper_tables()
    except (OSError, ValueError):
        return pd.DataFrame(columns=["family", "paper_obj", "paper_gap", "paper_s"])
    mm = paper[paper["solver"] == "mmfl"]
    return pd.DataFrame(
        {
            "family": mm["family"],
            "paper_obj": mm["obj"],
            "paper_gap": mm["gap"],
            "paper_s": mm["time"] / PAPER_INSTANCES,
        }
    )


def reference_means(runs: pd.DataFrame) -> pd.DataFrame:
    """Per family: the mean reference cost over the instances of ``runs`` (:func:`study_runs`,
    the instances every gap of the report is over), their count, first and last name, and how
    many are certified, so that the paper's mean Obj is set beside a mean on the same instances."""
    per = runs.groupby(["family", "instance"])[["ref", "certified"]].first().reset_index()
    per = per[per["ref"].notna()].sort_values(["family", "instance"])
    return per.groupby("family").agg(
        mean_ref=("ref", "mean"),
        instances=("ref", "size"),
        certified=("certified", "sum"),
        first=("instance", "first"),
        last=("instance", "last"),
    )


def paper_points(paper: pd.DataFrame, refs: pd.DataFrame) -> pd.DataFrame:
    """The paper's MMFL per family as a point the figures can draw honestly: its mean Obj (over
    its own 30 draws) relative to our mean reference on the report's instances, in %.  Its
    printed gap is to the best row of its own table, so it is not a gap to our references."""
    cols = ["family", "paper_obj", "paper_gap", "paper_s", "mean_ref", "ref_instances", "obj_vs_ref_pct"]
    rows = []
    for r in paper.sort_values("family").itertuples():
        if r.family not in refs.index or not refs.loc[r.family, "mean_ref"] > 0:
            continue
        ref = refs.loc[r.family]
        rows.append(
            {
                "family": r.family,
                "paper_obj": r.paper_obj,
                "paper_gap": r.paper_gap,
                "paper_s": r.paper_s,
                "mean_ref": float(ref["mean_ref"]),
                "ref_instances": int(ref["instances"]),
                "obj_vs_ref_pct": 100 * (float(r.paper_obj) / float(ref["mean_ref"]) - 1),
            }
        )
    return pd.DataFrame(rows, columns=cols)


def progress(runs: pd.DataFrame, sweep) -> str:
    """How much of ``sweep`` is stored, and up to which limit every solver's runs are."""
    planned = {
        (spec.label, bspec.label, inst.family, inst.name): bspec.time_limit for spec, inst, _, bspec in sweep.tasks()
    }
    stored = set(zip(runs["solver"], runs["budget"], runs["family"], runs["instance"]))
    missing = [limit for key, limit in planned.items() if key not in stored]
    done = len(planned) - len(missing)
    timed_missing = [limit for limit in missing if limit is not None]
    limits = sorted({limit for limit in planned.values() if limit is not None})
    complete = [t for t in limits if not timed_missing or t < min(timed_missing)]
    upto = f"every timed run up to {_limit_text(complete[-1])} is stored" if complete else "no limit is complete yet"
    return f"Study progress: {done} of {len(planned)} runs stored; {upto}" + (
        "." if not missing else "; rerunning the study's `gtspbench run` resumes it, limit by limit."
    )


def _limit_text(seconds: float) -> str:
    return f"{seconds * 1000:g} ms" if seconds < 1 else f"{seconds:g} s"


def _best_classical(cur: pd.DataFrame, fam: str, seconds: float) -> pd.Series | None:
    """The best anytime solver's row of ``cur`` at the largest limit <= ``seconds`` (all
    instances toured)."""
    g = cur[(cur["family"] == fam) & (cur["limit_s"] <= seconds * (1 + 1e-9)) & (cur["tours"] == cur["runs"])]
    if g.empty:
        return None
    return g[g["limit_s"] == g["limit_s"].max()].sort_values(["mean_gap", "solver"]).iloc[0]


def _ms(seconds: float) -> str:
    return f"{seconds * 1000:.3g} ms"


def _gap_text(row) -> str:
    """``1.23% [0.50, 2.10]`` (95% bootstrap over instances), marked when some tours are only
    the solver's construction."""
    ci = "" if pd.isna(row["gap_low"]) else f" [{row['gap_low']:.2f}, {row['gap_high']:.2f}]"
    built = int(row.get("construction_tours", 0) or 0)
    mark = f" ({built} of {int(row['tours'])} tours only its construction {CONSTRUCTION_MARK})" if built else ""
    return f"{row['mean_gap']:.2f}%{ci}{mark}"


def _classical_text(best: pd.Series | None, lead: str) -> str:
    if best is None:
        return f"{lead} no classical solver has a tour on every instance"
    norm = "" if pd.isna(best["limit_ref_s"]) else f", {_ms(best['limit_ref_s'])} normalised"
    return (
        f"{lead} the best classical solver, {best['solver']} at a {_ms(best['limit_s'])} "
        f"limit{norm}, reaches {_gap_text(best)}"
    )


NORMALISATION = (
    "Normalised times are seconds on the reference machine: measured seconds x the "
    "run's machine speed score (gtspbench/run/machine.py: the reference machine's "
    "calibration time over this machine's, for a fixed single-thread pure-Python "
    "workload; 1 = the reference machine).  The paper's GPU times cannot be "
    "normalised (its machine has no calibration) and are given as printed."
)
PAPER_TIME = (
    "the paper's Time is the total per test dataset of 30 instances (RTX 4080 Laptop "
    "GPU), so Time / 30 is a throughput over the dataset, not the latency of solving "
    "one instance"
)


def answer(cur: pd.DataFrame, pts: pd.DataFrame, paper: pd.DataFrame, refs: pd.DataFrame | None = None) -> list[str]:
    """Generated sentences, one paragraph per family (``refs``: :func:`reference_means` of the
    report's runs, so every reference is on the instances its gaps are over)."""
    out = []
    for fam in sorted(cur["family"].unique()):
        ours = pts[(pts["family"] == fam) & (pts["solver"] == MMFL_POINT)]
        pap = paper[paper["family"] == fam]
        parts = []
        if len(ours):
            row = ours.iloc[0]
            t, wall = float(row["net_s_median"]), float(row["wall_s_median"])
            norm = "" if pd.isna(row["net_ref_s_median"]) else f", {_ms(row['net_ref_s_median'])} normalised"
            parts.append(
                f"our MMFL ({MMFL_POINT}, {row['device']}, {row['torch_threads']} torch "
                f"thread(s)) is a latency: one instance at a time, {_ms(t)} per "
                f"instance (median, net of waiting for a core{norm}; {_ms(wall)} of "
                f"wall time) for a mean gap of {_gap_text(row)}"
                + _classical_text(_best_classical(cur, fam, t), "; within that time")
            )
        if len(pap):
            ps = float(pap["paper_s"].iloc[0])
            parts.append(
                f"{PAPER_TIME}: at its {_ms(ps)} per instance"
                + _classical_text(_best_classical(cur, fam, ps), "")
                + _paper_mmfl_text(pap, None if refs is None or fam not in refs.index else refs.loc[fam])
            )
        if parts:
            out.append(f"- **{fam}**: " + "; ".join(parts) + ".")
    return out


def _paper_mmfl_text(pap: pd.DataFrame, ref: pd.Series | None) -> str:
    """The paper's MMFL beside our reference on the same instances as the gaps (its draws are
    not ours); its own gap is to the best row of its table."""
    obj, gap = float(pap["paper_obj"].iloc[0]), float(pap["paper_gap"].iloc[0])
    text = f"; the paper's MMFL mean Obj, {obj:g} on its own 30 draws (different draws from ours)"
    if ref is not None and ref["mean_ref"] > 0:
        above = 100 * (obj / ref["mean_ref"] - 1)
        text += (
            f", is {abs(above):.1f}% {'above' if above >= 0 else 'below'} our mean reference "
            f"{ref['mean_ref']:.4g} on the {int(ref['instances'])} instances the gaps here "
            f"are over ({ref['first']} to {ref['last']}, {int(ref['certified'])} certified "
            "optimal)"
        )
    return text + f"; its printed gap, {gap:.2f}%, is to the best row of its own table"


# rollouts of a decode setting relative to greedy x8 (CPU time grows about linearly with them)
_ROLLOUT_FACTOR = {"greedy": {1: 1 / 8, 8: 1.0}, "sample": {1: 1 / 8, 8: 1.0}}


def _setting_factor(options: dict) -> float:
    mode, augment = options.get("mode", "greedy"), int(options.get("augment", 8))
    samples = int(options.get("samples", 16)) if mode == "sample" else 1
    return samples * _ROLLOUT_FACTOR.get(mode, {}).get(augment, augment / 8)


def estimate(sweep, store_runs: pd.DataFrame) -> pd.DataFrame:
    """Estimated wall time of ``sweep`` with one worker, per solver: the limits of the anytime
    solvers plus the harness's measured time between runs (store commits, IPC, worker start);
    ``exact`` at its stored median per family where it proved optimality (else its limit);
    the neural settings from their stored times per family, or greedy x8's scaled by rollouts."""
    runs = store_runs.copy()
    stamps = pd.to_datetime(runs["created_at"], errors="coerce", utc=True)
    gaps = stamps.sort_values().diff().dt.total_seconds()
    between = gaps - runs.loc[gaps.index, "wall_s"]
    between = between[(between > 0) & (between < 5)]  # consecutive runs of one sweep
    per_task = float(between.median()) if len(between) else 0.05
    exact = runs[(runs["solver_name"] == "exact") & (runs["status"] == "optimal")]
    exact_wall = exact.groupby("family")["wall_s"].median()
    proved = runs[runs["solver_name"] == "exact"].groupby("family")["status"].apply(lambda s: (s == "optimal").mean())
    neural = runs[runs["solver_name"].isin(NEURAL)]
    stored = neural.groupby(["family", "solver"])["wall_s"].median()
    greedy8 = neural[neural["options"].map(_meta).map(_setting_factor) == 1.0]
    greedy8 = greedy8.groupby("family")["wall_s"].median()
    rows = []
    for spec, inst, _, bspec in sweep.tasks():
        budget = bspec.resolve(inst)
        kind = "neural" if spec.name in NEURAL else spec.name if spec.name in ("exact", "insertion") else "anytime"
        if kind == "anytime":
            seconds = budget.time_limit or 0.0
        elif kind == "insertion":
            seconds = 0.001
        elif kind == "exact":
            share = proved.get(inst.family, 0.0)
            seconds = share * min(
                exact_wall.get(inst.family, budget.time_limit or 0.0), budget.time_limit or np.inf
            ) + (1 - share) * (budget.time_limit or 0.0)
        else:
            seconds = stored.get(
                (inst.family, spec.label),
                greedy8.get(inst.family, greedy8.median() if len(greedy8) else 1.0)
                * _setting_factor(dict(spec.options)),
            )
        rows.append({"solver": spec.label, "kind": kind, "seconds": seconds + per_task})
    return pd.DataFrame(rows).groupby(["kind", "solver"])["seconds"].agg(["size", "sum"]).reset_index()


def share_line(cur: pd.DataFrame) -> str:
    """How much of their wall limits the anytime solvers spent on a core (machine load)."""
    long = cur[
        (cur["limit_s"] >= 0.05) & cur["net_ratio_median"].notna() & (cur["ratio_median"] > 0.5)
    ]  # runs that used their limit
    if long.empty:
        return ""
    share = (long["net_ratio_median"] / long["ratio_median"]).median()
    return (
        f"The classical solvers' limits are wall-clock limits on the machine as it was: "
        f"runs that used their limit (50 ms and up) spent a median {100 * share:.0f}% of "
        "it on a core, the rest waiting for one (curve.csv: ratio and net ratio); the "
        "neural points are placed at their time net of such waits, which favours them."
    )


def _fmt_gap(x: float) -> str:
    return "-" if pd.isna(x) else f"{x:.2f}"


CONSTRUCTION_MARK = "‡"
CONSTRUCTION_NOTE = (
    f"{CONSTRUCTION_MARK}: some of the winner's tours are only its construction "
    "tour (no search ran, or its first round did not finish: lkh's \"insertion "
    'only", ortools "not started", pyvrp\'s skipped runs, memetic\'s insertion '
    "tour before its first generation ended; gtspbench/analysis/run_metadata.py); the "
    "count is in best_at_limit.csv."
)


def _best_cell(r) -> str:
    """``solver gap% [low, high]``: the interval is the 95% bootstrap over instances."""
    ci = "" if pd.isna(r.gap_low) else f" [{_fmt_gap(r.gap_low)}, {_fmt_gap(r.gap_high)}]"
    mark = CONSTRUCTION_MARK if r.construction_tours else ""
    return f"{r.best} {_fmt_gap(r.gap)}%{ci}{mark}"


def best_table_markdown(best: pd.DataFrame, limits: list[float] | None = None) -> str:
    if limits is not None:
        best = best[best["limit_s"].round(6).isin([round(x, 6) for x in limits])]
    cols = sorted(best["limit_s"].unique())
    head = "| family | " + " | ".join(_limit_text(c) for c in cols) + " |"
    lines = [head, "|---" * (len(cols) + 1) + "|"]
    for fam, g in best.groupby("family"):
        cell = {r.limit_s: r.best if pd.isna(r.gap) else _best_cell(r) for r in g.itertuples()}
        lines.append(f"| {fam} | " + " | ".join(cell.get(c, "") for c in cols) + " |")
    return "\n".join(lines)


def ratio_table_markdown(cur: pd.DataFrame, net: bool = False) -> str:
    """Per solver and limit over all families: median and maximum of wall used / limit, and
    the runs past the bound out of all (``net``: less the run-queue wait)."""
    prefix = "net_" if net else ""
    agg = (
        cur.groupby(["solver", "limit_s"])
        .agg(
            med=(f"{prefix}ratio_median", "median"),
            mx=(f"{prefix}ratio_max", "max"),
            over=(f"{prefix}over_bound", "sum"),
            runs=("runs", "sum"),
        )
        .reset_index()
    )
    cols = sorted(agg["limit_s"].unique())
    lines = ["| solver | " + " | ".join(_limit_text(c) for c in cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for solver, g in agg.groupby("solver"):
        cell = {r.limit_s: f"{r.med:.2f} / {r.mx:.2f} ({r.over}/{r.runs})" for r in g.itertuples()}
        lines.append(f"| {solver} | " + " | ".join(cell.get(c, "") for c in cols) + " |")
    return "\n".join(lines)


def report(all_runs: pd.DataFrame, sweep) -> tuple[dict[str, str], list[figures.Figure]]:
    """Every table (file name -> text), the generated answer, and the figures, from the
    stored runs ``all_runs``; :mod:`gtspbench.publish.rebuild` writes and checks them."""
    runs = study_runs(all_runs, sweep)
    if runs.empty:
        return {}, []
    cur, pts = curve(runs), points(runs)
    best = best_at_limit(cur, pts, planned_runs(sweep))
    texts = {}
    for name, frame in (
        ("curve.csv", cur),
        ("points.csv", pts),
        ("best_at_limit.csv", best),
        ("time_to_target.csv", time_to_target(runs)),
        ("primal_integral.csv", primal_integrals(runs)),
        ("machines.csv", machines(runs)),
    ):
        texts[name] = frame.to_csv(index=False, float_format="%.6g")
    est = estimate(sweep, all_runs)
    texts["estimate.csv"] = est.to_csv(index=False, float_format="%.1f")
    hours = est.groupby("kind")["sum"].sum() / 3600
    estimate_line = (
        f"Estimated wall time of this sweep with 1 worker: {hours.sum():.1f} h ("
        + ", ".join(f"{k} {v:.1f} h" for k, v in hours.items())
        + f"); with 2 workers about {hours.sum() / 2:.1f} h on 2 free cores "
        "(each solve then shares the machine, so times are less faithful)."
    )
    mach = machines(runs)
    machine_lines = [
        f"- {r.host} ({r.cpu}): {r.runs} runs, calibration {r.calibration_s * 1000:.2f} ms, "
        f"speed score {r.speed_score:.2f}"
        if r.calibrated
        else f"- {r.host} ({r.cpu}): {r.runs} runs, not calibrated (stored before gtspbench recorded it)"
        for r in mach.itertuples()
    ]
    paper, refs = paper_mmfl(), reference_means(runs)  # refs on the instances of the gaps
    text = [
        "# Time to quality (generated by `gtspbench rebuild`)",
        "",
        f"{len(runs)} runs on {runs['instance'].nunique()} instances; gaps to the best stored "
        "cost of each instance (certified where `exact` proved it).",
        "",
        progress(runs, sweep),
        "",
        *[f"**{n}**\n" for n in stale_notes(runs)],
        "## The answer",
        "",
        *answer(cur, pts, paper, refs),
        "",
        NORMALISATION,
        "",
        share_line(cur),
        "",
        estimate_line,
        "",
        "## Best solver and mean gap at each limit",
        "",
        f"Each cell: the winner, its mean gap and the {CONFIDENCE:.0%} BCa bootstrap interval "
        "of that mean over instances (gtspbench/analysis/statistics.py, seeded).  " + CONSTRUCTION_NOTE,
        "",
        best_table_markdown(best),
        "",
        "## Wall used / limit (median of the families' medians / maximum over runs)",
        "",
        "Solver.solve's wall time in the worker over the limit; the bound is 1 + max(1 ms / t, "
        "5%), and in brackets the runs past it out of all.  The harness's overhead (result "
        "pickling and IPC, `harness_wall_s - wall_s`) is in curve.csv, beside it.",
        "",
        ratio_table_markdown(cur),
        "",
        "The same, less the time the worker was runnable but waited for a core (machine "
        "load, from the kernel's schedstat):",
        "",
        ratio_table_markdown(cur, net=True),
        "",
        "## Machines (single-thread calibration, gtspbench/run/machine.py; speed score 1 = the "
        "reference machine; curve.csv's limit_ref_s = limit x speed score)",
        "",
        *machine_lines,
        "",
    ]
    texts["ANSWER.md"] = "\n".join(text)
    readme = [
        "![gap against time, n100-m20](results/time-to-quality/gap_vs_time_n100-m20.png)",
        "",
        *answer(cur, pts, paper, refs),
        "",
        progress(runs, sweep),
        "",
        *[f"**{n}**\n" for n in stale_notes(runs)],
        NORMALISATION,
        "",
        CONSTRUCTION_NOTE,
        "",
        best_table_markdown(best, [0.005, 0.02, 0.1, 1.0, 10.0]),
        "",
    ]
    texts["readme.md"] = "\n".join(readme)  # the README's time-to-quality section
    return texts, _figures(runs, cur, pts, paper_points(paper, refs))


def figure_notes(c: pd.DataFrame) -> list[str]:
    """What a family's gap-against-time figure cannot show by itself: the limits a solver was
    not run at, and the runs that ended before their limit on the solver's own stopping rule
    (so a longer limit need not give a better tour)."""
    notes = []
    limits = set(c["limit_s"])
    for solver, g in c.groupby("solver"):
        untried = sorted(limits - set(g["limit_s"]))
        if untried:
            notes.append(f"{solver}: not run at " + ", ".join(_limit_text(t) for t in untried))
        stopped = g[g["own_stop"] > 0]
        if len(stopped):
            notes.append(
                f"{solver}: {int(stopped['own_stop'].sum())} of {int(g['runs'].sum())} "
                f"runs ended before their limit on its own stopping rule (from "
                f"{_limit_text(stopped['limit_s'].min())})"
            )
    return notes


def _figures(runs: pd.DataFrame, cur: pd.DataFrame, pts: pd.DataFrame, paper_pts: pd.DataFrame) -> list[figures.Figure]:
    """The figures, each drawn from its sidecar's data alone (every drawn point is in it)."""
    from gtspbench.publish import time_to_quality_plots as plots

    figs = []
    for fam in sorted(cur["family"].unique()):
        c = cur[cur["family"] == fam].sort_values(["solver", "limit_s"])
        data = {
            "family": fam,
            "curve": c.to_csv(index=False, float_format="%.6g"),
            "points": pts[pts["family"] == fam].sort_values("solver").to_csv(index=False, float_format="%.6g"),
            "paper": paper_pts[paper_pts["family"] == fam].to_csv(index=False, float_format="%.6g"),
            "notes": figure_notes(c),
        }
        figs.append(figures.Figure(f"gap_vs_time_{fam}", data, lambda path, d=data: plots.gap_vs_time(d, path), len(c)))
    timed = runs[(runs["kind"] == "anytime") & runs["time_limit"].notna()]
    timed = timed.assign(cost=timed["cost"].where(timed["has_tour"]))  # no tour: an empty cost
    cols = ["family", "instance", "solver", "time_limit", "cost", "construction"]
    profile_data = {"runs": timed.sort_values(cols[:4])[cols].to_csv(index=False, float_format="%.9g")}
    figs.append(
        figures.Figure("profile", profile_data, lambda path, d=profile_data: plots.profile(d, path), len(timed))
    )
    return figs


def write_report(all_runs: pd.DataFrame, sweep, out_dir: Path) -> list[Path]:
    """Write :func:`report` into ``out_dir`` (tables, answer, figures with their data)."""
    texts, figs = report(all_runs, sweep)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    for name, text in texts.items():
        (out_dir / name).write_text(text)
        files.append(out_dir / name)
    for fig in figs:
        (out_dir / f"{fig.name}.json").write_text(fig.sidecar())
        files += [out_dir / f"{fig.name}.json", fig.draw(out_dir / f"{fig.name}.png")]
    return files
