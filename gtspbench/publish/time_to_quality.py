"""Time to quality: every solver on one time axis, from the store (`gtspbench time-to-quality`).

The question a robot planner asks: *under my latency budget, which solver gives the shortest
tour?*  This module reads a sweep's runs (:func:`study_runs`) and writes the report folder;
the metrics are :mod:`gtspbench.analysis.time_to_quality`, the sentences about the paper's
MMFL :mod:`gtspbench.paper.mmfl_sentences`, the figures
:mod:`gtspbench.publish.time_to_quality_plots`.  Each anytime solver ran once per wall-clock
limit (it plans its search by the limit) and recorded its improvement trajectory; each neural
decode setting ran once, a point on the time axis at its measured wall time (everything from
instance to tour, one instance at a time); ``exact`` gives the time to proof; tours made
elsewhere (`gtspbench evaluate`) are rows of their own at their declared times.  Written to
``results/time-to-quality/``:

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
- ``external.csv`` (only when the store has tours made elsewhere on the sweep's instances):
  per family and row, the mean gap and the median *declared* time per instance, with how it
  was declared; these rows compete nowhere, their times being from another machine and clock;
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

import functools
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from gtspbench.analysis.references import has_tour, references, with_gaps
from gtspbench.analysis.run_metadata import construction_only, own_stop
from gtspbench.analysis.selection import current_runs, sweep_pairs
from gtspbench.analysis.statistics import CONFIDENCE
from gtspbench.analysis.tables import stale_flags, stale_notes
from gtspbench.analysis.time_to_quality import (
    ANYTIME,
    CONSTRUCTION_MARK,
    EXACT,
    EXTERNAL_KIND,
    NEURAL,
    best_at_limit,
    curve,
    machines,
    points,
    primal_integrals,
    reference_means,
    run_kinds,
    time_to_target,
)
from gtspbench.paper.mmfl_sentences import NORMALISATION, answer, paper_mmfl, paper_points
from gtspbench.publish import figures
from gtspbench.publish.manifest import TIME_TO_QUALITY_DIR
from gtspbench.run.declared_times import declared, timing_of
from gtspbench.solver_api import SolverKind
from gtspbench.store import decoded_mapping as _meta

if TYPE_CHECKING:
    from gtspbench.run.runner import Sweep


README_LIMITS = (0.005, 0.02, 0.05, 0.1, 1.0, 10.0)  # the README's best-at-limit columns (those run)
FIGURE_FAMILY = "n100-m20"  # the README's figure, when the study has the family (else its first)


def study_runs(runs: pd.DataFrame, sweep: Sweep) -> pd.DataFrame:
    """The sweep's runs (each solver's current configuration) with gaps to the references of
    all ``runs``, plus, on the same instances, every stored run of an exact solver (time to
    proof) and every tour made elsewhere (declared times: external rows); each run's ``kind``
    (:func:`gtspbench.analysis.time_to_quality.run_kinds`)."""
    if runs.empty:
        return runs
    refs = references(runs)
    pairs = sweep_pairs(sweep)
    names = {(i.family, i.name) for i in sweep.instances}
    on_instances = [(f, i) in names for f, i in zip(runs["family"], runs["instance"])]
    chosen = [(s, b) in pairs for s, b in zip(runs["solver"], runs["budget"])]
    beside = (runs["solver_kind"].eq(EXACT) | declared(runs)).to_numpy()
    keep = np.asarray(on_instances) & (np.asarray(chosen) | beside)
    out = with_gaps(current_runs(runs[keep]), refs)
    meta = out["metadata"].map(_meta)
    out["trajectory"] = meta.map(lambda m: m.get("trajectory"))
    out["harness_wall_s"] = meta.map(lambda m: m.get("harness_wall_s", np.nan)).astype(float)
    out["run_queue_wait_s"] = meta.map(lambda m: m.get("run_queue_wait_s", np.nan)).astype(float)
    out["speed_score"] = pd.to_numeric(out["machine"].map(_meta).map(lambda m: m.get("speed_score")), errors="coerce")
    out["has_tour"] = has_tour(out)
    # the tour is the solver's construction, no search's (marked in tables, hollow in figures)
    out["construction"] = out["has_tour"] & meta.map(construction_only).astype(bool)
    out["own_stop"] = meta.map(own_stop).astype(bool)
    out["kind"] = run_kinds(out)
    return out


def planned_runs(sweep: Sweep) -> pd.DataFrame:
    """The sweep's timed runs per family, limit and solver (what a complete cell needs)."""
    rows = [
        (inst.family, bspec.time_limit, spec.label)
        for spec, inst, _, bspec in sweep.tasks()
        if bspec.time_limit is not None
    ]
    frame = pd.DataFrame(rows, columns=["family", "limit_s", "solver"])
    return frame.groupby(["family", "limit_s", "solver"]).size().rename("planned").reset_index()


def external_points(runs: pd.DataFrame) -> pd.DataFrame:
    """Tours made elsewhere: per family and row, the mean gap and the median declared time
    per instance (:func:`gtspbench.analysis.time_to_quality.points`), and how the times were
    declared (:mod:`gtspbench.run.declared_times`)."""
    pts = points(runs, EXTERNAL_KIND)
    cols = ["family", "solver", "runs", "tours", "mean_gap", "gap_low", "gap_high", "wall_s_median"]
    mine = runs[runs["kind"] == EXTERNAL_KIND]
    timing = mine.groupby(["family", "solver"])["environment"].agg(
        lambda e: "; ".join(sorted({timing_of(x) for x in e}))
    )
    out = pts[cols].rename(columns={"wall_s_median": "declared_s_median"})
    out["timing"] = [timing.get((f, s), "") for f, s in zip(out["family"], out["solver"])]
    return out


def external_table_markdown(ext: pd.DataFrame) -> str:
    """The external rows, their times marked declared (not measured)."""
    lines = [
        "| family | row (tours made elsewhere) | tours | mean gap % [95% CI] | declared s per instance (median) | "
        "how the time was obtained |",
        "|---|---|---|---|---|---|",
    ]
    for r in ext.to_dict("records"):
        ci = "" if pd.isna(r["gap_low"]) else f" [{_fmt_gap(r['gap_low'])}, {_fmt_gap(r['gap_high'])}]"
        seconds = "-" if pd.isna(r["declared_s_median"]) else f"{r['declared_s_median']:.4g} (declared)"
        lines.append(
            f"| {r['family']} | {r['solver']} | {r['tours']}/{r['runs']} | {_fmt_gap(r['mean_gap'])}{ci} | "
            f"{seconds} | {r['timing']} |"
        )
    return "\n".join(lines)


EXTERNAL_NOTE = (
    "Tours made elsewhere (`gtspbench evaluate`): validated and costed here like any run, with "
    "gaps to the same references; their times are declared, not measured (another machine, "
    "another clock, perhaps a batch), so these rows compete at no limit and are in no other "
    "table or figure of this report."
)


def progress(runs: pd.DataFrame, sweep: Sweep) -> str:
    """How much of ``sweep`` is stored under the current identity, and up to which limit every
    solver's runs are: a stale run counts as still to run, because a rerun replaces it."""
    planned = {
        (spec.label, bspec.label, inst.family, inst.name): bspec.time_limit for spec, inst, _, bspec in sweep.tasks()
    }
    key_columns = ["solver", "budget", "family", "instance"]
    current = set(runs.loc[~stale_flags(runs), key_columns].itertuples(index=False, name=None))
    stored = set(runs[key_columns].itertuples(index=False, name=None))
    missing = [limit for key, limit in planned.items() if key not in current]
    stale = sum(1 for key in planned if key in stored and key not in current)
    done = len(planned) - len(missing)
    timed_missing = [limit for limit in missing if limit is not None]
    limits = sorted({limit for limit in planned.values() if limit is not None})
    complete = [t for t in limits if not timed_missing or t < min(timed_missing)]
    upto = f"every timed run up to {_limit_text(complete[-1])} is current" if complete else "no limit is complete yet"
    return (
        f"Study progress: {done} of {len(planned)} runs stored and current"
        + (f" ({stale} stale)" if stale else "")
        + f"; {upto}"
        + ("." if not missing else "; rerunning the study's `gtspbench run` resumes it, limit by limit.")
    )


def _limit_text(seconds: float) -> str:
    return f"{seconds * 1000:g} ms" if seconds < 1 else f"{seconds:g} s"


CONSTRUCTION_HEURISTIC = "insertion"  # stops at once whatever its limit: charged 1 ms a run


def estimate(sweep: Sweep, store_runs: pd.DataFrame) -> pd.DataFrame:
    """Estimated wall time of ``sweep`` with one worker, per solver: the limits of the anytime
    solvers plus the harness's measured time between runs (store commits, IPC, worker start);
    an exact solver at its stored median per family where it proved optimality (else its
    limit); a neural row at its stored median time per family, else the median of its
    solver's other stored settings there (else anywhere, else 1 s)."""
    runs = store_runs.copy()
    stamps = pd.to_datetime(runs["created_at"], errors="coerce", utc=True)
    gaps = stamps.sort_values().diff().dt.total_seconds()
    between = gaps - runs.loc[gaps.index, "wall_s"]
    between = between[(between > 0) & (between < 5)]  # consecutive runs of one sweep
    per_task = float(between.median()) if len(between) else 0.05
    exact = runs[runs["solver_kind"] == EXACT]
    exact_wall = exact[exact["status"] == "optimal"].groupby("family")["wall_s"].median()
    proved = exact.groupby("family")["status"].apply(lambda s: (s == "optimal").mean())
    neural = runs[runs["solver_kind"] == NEURAL]
    stored = neural.groupby(["family", "solver"])["wall_s"].median()
    by_name = neural.groupby(["family", "solver_name"])["wall_s"].median()
    anywhere = neural.groupby("solver_name")["wall_s"].median()
    rows = []
    for spec, inst, _, bspec in sweep.tasks():
        budget = bspec.resolve(inst)
        kind = SolverKind(spec.solver_class().kind).value
        if kind not in (NEURAL, EXACT):
            kind = CONSTRUCTION_HEURISTIC if spec.name == CONSTRUCTION_HEURISTIC else ANYTIME
        if kind == ANYTIME:
            seconds = budget.time_limit or 0.0
        elif kind == CONSTRUCTION_HEURISTIC:
            seconds = 0.001
        elif kind == EXACT:
            share = proved.get(inst.family, 0.0)
            seconds = share * min(
                exact_wall.get(inst.family, budget.time_limit or 0.0), budget.time_limit or np.inf
            ) + (1 - share) * (budget.time_limit or 0.0)
        else:
            seconds = stored.get(
                (inst.family, spec.label),
                by_name.get((inst.family, spec.name), anywhere.get(spec.name, 1.0)),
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


CONSTRUCTION_NOTE = (
    f"{CONSTRUCTION_MARK}: some of the winner's tours are only its construction "
    "tour (no search ran, or its first round did not finish: lkh's \"insertion "
    'only", ortools "not started", pyvrp\'s skipped runs, memetic\'s insertion '
    "tour before its first generation ended; gtspbench/analysis/run_metadata.py); the "
    "count is in best_at_limit.csv."
)


def _best_cell(r: Any) -> str:  # an itertuples row of the best-at-limit table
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
        rows: Iterable[Any] = g.itertuples()  # a field per column
        cell = {r.limit_s: r.best if pd.isna(r.gap) else _best_cell(r) for r in rows}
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


def report(
    all_runs: pd.DataFrame, sweep: Sweep, folder: str = TIME_TO_QUALITY_DIR
) -> tuple[dict[str, str], list[figures.Figure]]:
    """Every table (file name -> text), the generated answer, and the figures, from the
    stored runs ``all_runs``; :mod:`gtspbench.publish.rebuild` writes and checks them
    (``folder``: where they are committed, which the README section's figure links to)."""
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
    ext = external_points(runs)
    if len(ext):
        texts["external.csv"] = ext.to_csv(index=False, float_format="%.6g")
    est = estimate(sweep, all_runs)
    texts["estimate.csv"] = est.to_csv(index=False, float_format="%.1f")
    hours = est.groupby("kind")["sum"].sum() / 3600
    estimate_line = (
        f"Estimated wall time of this sweep with 1 worker: {hours.sum():.1f} h ("
        + ", ".join(f"{k} {v:.1f} h" for k, v in hours.items())
        + f"); with 2 workers about {hours.sum() / 2:.1f} h on 2 free cores "
        "(each solve then shares the machine, so times are less faithful)."
    )
    mach: Iterable[Any] = machines(runs).itertuples()  # a field per column
    machine_lines = [
        f"- {r.host} ({r.cpu}): {r.runs} runs, calibration {r.calibration_s * 1000:.2f} ms, "
        f"speed score {r.speed_score:.2f}"
        if r.calibrated
        else f"- {r.host} ({r.cpu}): {r.runs} runs, not calibrated (stored before gtspbench recorded it)"
        for r in mach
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
        *_external_section(ext),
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
    families = sorted(cur["family"].unique())
    shown = FIGURE_FAMILY if FIGURE_FAMILY in families else families[0]
    readme = [
        f"![gap against time, {shown}]({folder}/gap_vs_time_{shown}.png)",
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
        best_table_markdown(best, list(README_LIMITS)),
        "",
    ]
    texts["readme.md"] = "\n".join(readme)  # the README's time-to-quality section
    return texts, _figures(runs, cur, pts, paper_points(paper, refs))


def _external_section(ext: pd.DataFrame) -> list[str]:
    """ANSWER.md's rows of tours made elsewhere, when there are any."""
    if ext.empty:
        return []
    return ["## Tours made elsewhere (declared times)", "", EXTERNAL_NOTE, "", external_table_markdown(ext), ""]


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
            "notes": figure_notes(c) + stale_notes(runs[runs["family"] == fam]),
        }
        figs.append(figures.Figure(f"gap_vs_time_{fam}", data, functools.partial(plots.gap_vs_time, data), len(c)))
    timed = runs[(runs["kind"] == ANYTIME) & runs["time_limit"].notna()]
    timed = timed.assign(cost=timed["cost"].where(timed["has_tour"]))  # no tour: an empty cost
    timed = timed.assign(stale=stale_flags(timed).astype(int))  # the profiles mark stale rows
    cols = ["family", "instance", "solver", "time_limit", "cost", "construction", "stale"]
    profile_data = {
        "runs": timed.sort_values(cols[:4])[cols].to_csv(index=False, float_format="%.9g"),
        "notes": stale_notes(timed),
    }
    figs.append(figures.Figure("profile", profile_data, functools.partial(plots.profile, profile_data), len(timed)))
    return figs


def write_report(all_runs: pd.DataFrame, sweep: Sweep, out_dir: Path) -> list[Path]:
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
