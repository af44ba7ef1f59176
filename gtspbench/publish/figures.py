"""The figures of the benchmark as data: each :class:`Figure` holds the numbers it plots (kept
beside the PNG as a JSON sidecar, which `gtspbench rebuild --check` compares instead of pixels)
and draws itself on demand, so checking never needs a plotting backend.

Route maps per family (one panel per distinct best tour), the performance profiles (one per
budget), gap and time against n on the scale families, and the per-instance gap distributions
per family come from the ``bench`` study's current runs; gap against time from the ``anytime``
study's, on the instances every solver ran at every limit; the family figures from the committed
datasets (the generators' instances, checked by `gtspbench datasets verify`).  Every figure is
drawn from its sidecar's data (and the instance it names), so a check of the sidecar is a check
of every drawn point.
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from gtspbench.analysis.references import references, with_gaps
from gtspbench.analysis.run_metadata import construction_only, own_stop
from gtspbench.analysis.selection import with_tour
from gtspbench.analysis.statistics import mean_interval, per_instance
from gtspbench.analysis.tables import declared_notes, row_labels, row_order, stale_flags, stale_notes
from gtspbench.instance import Instance
from gtspbench.instances.datasets import load
from gtspbench.instances.families import ALL_FAMILIES, FAMILIES, ROBOTICS, SCALE, SCALE_UP
from gtspbench.paper.layout import family_title
from gtspbench.store import decoded, decoded_mapping

FAMILY_FIGURE_INDICES = (0, 1, 2)


# each figure's drawing: its module is imported only to draw (matplotlib is slow to import)
def _draw_family(family: str, instances: list[Instance], path: Path) -> Path:
    from gtspbench.publish.plots import family_figure

    return family_figure(family, instances, path)


def _draw_routes(family: str, data: dict[str, Any], path: Path) -> Path:
    from gtspbench.publish.plots import route_map

    return route_map(load(family, 0), data, path)


def _draw_profile(data: dict[str, Any], path: Path) -> Path:
    from gtspbench.publish.plots import performance_profile

    return performance_profile(_profile_panels(data), path)


def _draw_gap_vs_time(data: dict[str, Any], path: Path) -> Path:
    """The gap-against-time drawing, shared with the time-to-quality study's figures."""
    from gtspbench.publish.time_to_quality_plots import gap_vs_time

    return gap_vs_time(data, path)


def _draw_gap_vs_n(data: dict[str, Any], path: Path) -> Path:
    from gtspbench.publish.plots import gap_vs_n

    return gap_vs_n(data, path)


def _draw_gap_distributions(data: dict[str, Any], path: Path) -> Path:
    from gtspbench.publish.plots import gap_distributions

    return gap_distributions(data, path)


@dataclass(frozen=True)
class Figure:
    name: str  # file stem: <name>.png and <name>.json
    data: dict[str, Any]
    draw: Callable[[Path], Path]  # writes the PNG to the given path
    runs: int  # stored runs behind it (0: drawn from the generators)

    def sidecar(self) -> str:
        return json.dumps(self.data, indent=1, sort_keys=True) + "\n"


def _robot_figure(family: str) -> Figure:
    """A robot family's figure (racks, walls, headings: :mod:`gtspbench.publish.site_figures`)."""
    insts = [load(family, i) for i in FAMILY_FIGURE_INDICES]
    data = {
        "family": family,
        "instances": [
            {
                "name": inst.name,
                "n": int(inst.n),
                "m": int(inst.m),
                "costs_sha256": hashlib.sha256(inst.costs.tobytes()).hexdigest(),
            }
            for inst in insts
        ],
    }

    def draw(path: Path, f: str = family) -> Path:
        from gtspbench.publish.site_figures import robot_family_figure

        return robot_family_figure(f, path.parent, FAMILY_FIGURE_INDICES, path)

    return Figure(f"family-{family}", data, draw, 0)


def family_figures() -> list[Figure]:
    """Three instances of each family coloured by cluster; the data is what identifies them."""
    out = [_robot_figure(f) for f in ROBOTICS]
    for family in FAMILIES + SCALE_UP:
        insts = [load(family, i) for i in FAMILY_FIGURE_INDICES]  # the committed datasets
        data = {
            "family": family,
            "instances": [
                {
                    "name": inst.name,
                    "n": int(inst.n),
                    "m": int(inst.m),
                    "coords_sha256": _coords_sha256(inst),
                    "clusters": [int(c) for c in inst.cluster_of],
                }
                for inst in insts
            ],
        }
        out.append(Figure(f"family-{family}", data, functools.partial(_draw_family, family, insts), 0))
    return out


def _coords_sha256(inst: Instance) -> str:
    assert inst.coords is not None  # the families' generators place every vertex
    return hashlib.sha256(inst.coords.tobytes()).hexdigest()


def _canonical(tour: list[int]) -> tuple[int, ...]:
    """The same closed tour however it is rotated or walked (a route map draws it the same)."""
    k = tour.index(min(tour))
    forward = tour[k:] + tour[:k]
    backward = [forward[0]] + forward[1:][::-1]
    return tuple(min(forward, backward))


def _with_gaps(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with ``gap`` (%) to the best stored cost of each instance, where not given."""
    if "gap" in runs.columns:
        return runs
    return with_gaps(runs, references(runs))


def route_maps(runs: pd.DataFrame) -> list[Figure]:
    """The distinct best tours on instance 000 of each family (``runs``: the bench study's): a
    panel per distinct tour, naming every solver that found it, with its cost and gap."""
    ok = _with_gaps(with_tour(runs))
    out = []
    for family in FAMILIES:
        rows = ok[(ok["family"] == family) & (ok["instance"] == f"{family}-000")]
        if rows.empty:
            continue
        panels: dict[tuple[int, ...], dict[str, Any]] = {}
        for solver, g in sorted(rows.groupby("solver"), key=lambda kv: kv[0]):
            r = g.sort_values(["cost", "id"]).iloc[0]
            tour = [int(v) for v in decoded(r["tour"])]
            panel = panels.setdefault(
                _canonical(tour),
                {"solvers": [], "tour": tour, "cost": float(r["cost"]), "gap": float(r["gap"]), "construction": False},
            )
            panel["solvers"].append(solver)
            panel["construction"] |= construction_only(decoded_mapping(r["metadata"]))
        data = {
            "instance": f"{family}-000",  # the drawn points: these coordinates, these tours
            "coords_sha256": _coords_sha256(load(family, 0)),
            "panels": sorted(panels.values(), key=lambda d: (d["cost"], d["solvers"])),
        }
        out.append(
            Figure(
                f"routes-{family}",
                data,
                functools.partial(_draw_routes, family, data),
                len(rows),
            )
        )
    return out


def performance_profile(runs: pd.DataFrame) -> list[Figure]:
    """Dolan-More profiles over the family instances, one panel per budget with only the
    solvers tried under it (``runs``: the bench study's); a budget one solver ran is left out."""
    ok = runs[runs["family"].isin(FAMILIES)]
    ok = ok.assign(cost=ok["cost"].where(ok.index.isin(with_tour(ok).index)))  # no tour: empty
    if ok.empty:
        return []
    data: dict[str, Any] = {"budgets": {}}
    for budget, g in sorted(ok.groupby("budget"), key=lambda kv: kv[0]):
        if g["solver"].nunique() < 2:
            data.setdefault("left_out", []).append(f"{budget}: only {g['solver'].iloc[0]}")
            continue
        costs = g.groupby(["family", "instance", "solver"])["cost"].mean().unstack("solver")
        data["budgets"][budget] = {
            "solvers": [str(c) for c in costs.columns],
            "instances": [f"{f}/{i}" for f, i in costs.index],
            "costs": [[None if pd.isna(v) else float(v) for v in row] for row in costs.to_numpy()],
        }
    if not data["budgets"]:
        return []
    return [
        Figure(
            "performance-profile",
            data,
            functools.partial(_draw_profile, data),
            len(ok),
        )
    ]


def _profile_panels(data: dict[str, Any]) -> dict[str, pd.DataFrame]:
    """The sidecar's costs back as one frame per budget (what the profile draws)."""
    return {
        f"budget {b}": pd.DataFrame(d["costs"], index=d["instances"], columns=d["solvers"], dtype=float)
        for b, d in data["budgets"].items()
    }


def gap_vs_time(runs: pd.DataFrame) -> list[Figure]:
    """Mean gap against the wall-clock limit (``runs``: the anytime study's, with gaps), on the
    one family and the instances every solver ran at every limit, with bootstrap bands."""
    timed = runs[runs["budget"].str.startswith("t=")]
    if timed["time_limit"].nunique() < 2 or timed["family"].nunique() != 1:
        return []
    cells = timed.groupby(["solver", "time_limit"])["instance"].apply(frozenset)
    common = sorted(frozenset.intersection(*cells)) if len(cells) else []
    timed = _with_gaps(timed[timed["instance"].isin(common)])
    timed = timed.assign(toured=timed.index.isin(with_tour(timed).index))
    rows = []
    for (solver, limit), g in timed.groupby(["solver", "time_limit"]):
        ok = g[g["toured"]]
        ci = mean_interval(ok["gap"])
        built = sum(construction_only(decoded_mapping(m)) for m in ok["metadata"])
        stopped = sum(own_stop(decoded_mapping(m)) for m in g["metadata"])
        rows.append(
            {
                "solver": solver,
                "limit_s": float(limit),
                "runs": len(g),
                "tours": len(ok),
                "mean_gap": ci.mean,
                "gap_low": ci.low,
                "gap_high": ci.high,
                "construction_tours": int(built),
                "own_stop": int(stopped),
            }
        )
    curve = pd.DataFrame(rows)
    family = str(timed["family"].iloc[0])
    notes = [f"{len(common)} instances, the same for every solver and limit: {common[0]} to {common[-1]}"]
    notes += [
        f"{s}: {int(g['own_stop'].sum())} of {int(g['runs'].sum())} runs ended before their "
        "limit on its own stopping rule"
        for s, g in curve.groupby("solver")
        if g["own_stop"].sum()
    ]
    data = {
        "family": f"{family} (the anytime study)",
        "instances": common,
        "curve": curve.to_csv(index=False, float_format="%.6g"),
        "points": "",
        "paper": "",
        "notes": notes,
    }
    return [Figure("gap-vs-time", data, functools.partial(_draw_gap_vs_time, data), len(timed))]


def _number(value: float) -> float | None:
    """A sidecar's number: None where there is none (an interval of one instance)."""
    return None if pd.isna(value) else float(value)


def _labelled(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with ``row``: the tables' row label (budget, stale and declared marks)."""
    return runs.assign(row=row_labels(runs))


def _marks_notes(runs: pd.DataFrame) -> list[str]:
    """What the labels' marks stand for, and that a point counting stale runs is hollow."""
    stale = stale_notes(runs)
    hollow = ["Hollow markers: the point counts stale runs (the † rows)."] if stale else []
    return hollow + stale + declared_notes(runs)


def gap_vs_n(runs: pd.DataFrame) -> list[Figure]:
    """Per row (``runs``: the bench study's, with gaps), the mean gap over the instances with a
    tour (with its 95% BCa interval) and the mean CPU seconds per instance over every run,
    against n on the scale families the study ran; exact's row, which makes the references, is
    drawn for its time."""
    scale = [f for f in SCALE + SCALE_UP if f in set(runs["family"])]
    if len(scale) < 2:
        return []
    sub = _labelled(_with_gaps(runs[runs["family"].isin(scale)]))
    # the stored n counts the depot: vertex 0 of every generated instance, beside the n points
    sizes = {f: int(g["n"].max()) - 1 for f, g in sub.groupby("family")}
    instances = sub.groupby("family")["instance"].nunique()
    rows, notes = [], []
    for row in row_order(sub):
        mine = sub[sub["row"] == row]
        points = []
        for family in scale:
            g = mine[mine["family"] == family]
            if g.empty:
                continue
            gaps = per_instance(with_tour(g), (), "gap")["gap"]
            ci = mean_interval(gaps)
            n, count = sizes[family], int(instances[family])
            cpu = _number(per_instance(g, (), "cpu_s")["cpu_s"].mean())
            points.append(
                {
                    "family": family,
                    "n": n,
                    "instances": count,
                    "tours": len(gaps),
                    "mean_gap": _number(ci.mean),
                    "gap_low": _number(ci.low),
                    "gap_high": _number(ci.high),
                    "mean_cpu_s": cpu,
                    "stale": int(stale_flags(g).sum()),
                }
            )
            if cpu == 0:
                notes.append(f"{row} at n={n}: a mean CPU time of 0 s (below the clock's resolution), not drawn")
            if len(gaps) < count:
                notes.append(f"{row} at n={n}: a tour on {len(gaps)} of {count} instances (its mean gap is over those)")
        rows.append({"row": row, "points": points})
    notes += _marks_notes(sub)
    if (sub["solver_name"] == "exact").any():
        notes.append("exact makes the references (the best stored tours): drawn for its time.")
    notes.append("The paper's MMFL values are not drawn: its instances are other draws of these families.")
    data = {"families": scale, "rows": rows, "notes": notes}
    return [Figure("gap-vs-n", data, functools.partial(_draw_gap_vs_n, data), len(sub))]


def gap_distributions(runs: pd.DataFrame) -> list[Figure]:
    """Per family and row (``runs``: the bench study's, with gaps), the gap of every instance
    (its mean over seeds; None: no tour), so that spread and outliers show, not only the mean."""
    if runs.empty:
        return []
    sub = _labelled(_with_gaps(runs))
    stored = set(sub["family"])
    order = [f for f in ALL_FAMILIES if f in stored] + sorted(stored - set(ALL_FAMILIES))
    rows = row_order(sub)
    panels = []
    for family in order:
        fam = sub[sub["family"] == family]
        names = sorted(fam["instance"].unique())
        cells = []
        for row in rows:
            g = fam[fam["row"] == row]
            if g.empty:
                continue
            gaps = per_instance(with_tour(g), (), "gap").set_index("instance")["gap"].reindex(names)
            cells.append({"row": row, "gaps": [_number(v) for v in gaps], "stale": int(stale_flags(g).sum())})
        panels.append({"family": family, "title": family_title(family), "instances": names, "rows": cells})
    data = {"rows": rows, "families": panels, "notes": _marks_notes(sub)}
    return [Figure("gap-distributions", data, functools.partial(_draw_gap_distributions, data), len(sub))]
