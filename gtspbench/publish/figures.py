"""The figures of the benchmark as data: each :class:`Figure` holds the numbers it plots (kept
beside the PNG as a JSON sidecar, which `gtspbench rebuild --check` compares instead of pixels)
and draws itself on demand, so checking never needs a plotting backend.

Route maps per family (one panel per distinct best tour) and the performance profiles (one per
budget) come from the ``bench`` study's current runs; gap against time from the ``anytime``
study's, on the instances every solver ran at every limit; the family figures from the committed
datasets (the generators' instances, checked by `gtspbench datasets verify`).  Every figure is
drawn from its sidecar's data (and the instance it names), so a check of the sidecar is a check
of every drawn point.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from gtspbench.analysis.references import references, with_gaps
from gtspbench.analysis.run_metadata import construction_only, own_stop, parse
from gtspbench.analysis.selection import with_tour
from gtspbench.analysis.statistics import mean_interval
from gtspbench.instances.datasets import load
from gtspbench.instances.families import FAMILIES, ROBOTICS, SCALE_UP

FAMILY_FIGURE_INDICES = (0, 1, 2)


def _plots():
    """The drawing module, imported only to draw (matplotlib is slow to import)."""
    from gtspbench.publish import plots

    return plots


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
                    "coords_sha256": hashlib.sha256(inst.coords.tobytes()).hexdigest(),
                    "clusters": [int(c) for c in inst.cluster_of],
                }
                for inst in insts
            ],
        }
        out.append(
            Figure(f"family-{family}", data, lambda path, f=family, i=insts: _plots().family_figure(f, i, path), 0)
        )
    return out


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
            tour = [int(v) for v in json.loads(r["tour"])]
            panel = panels.setdefault(
                _canonical(tour),
                {"solvers": [], "tour": tour, "cost": float(r["cost"]), "gap": float(r["gap"]), "construction": False},
            )
            panel["solvers"].append(solver)
            panel["construction"] |= construction_only(parse(r["metadata"]))
        data = {
            "instance": f"{family}-000",  # the drawn points: these coordinates, these tours
            "coords_sha256": hashlib.sha256(load(family, 0).coords.tobytes()).hexdigest(),
            "panels": sorted(panels.values(), key=lambda d: (d["cost"], d["solvers"])),
        }
        out.append(
            Figure(
                f"routes-{family}",
                data,
                lambda path, f=family, d=data: _plots().route_map(load(f, 0), d, path),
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
            lambda path, d=data: _plots().performance_profile(_profile_panels(d), path),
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
        built = sum(construction_only(parse(m)) for m in ok["metadata"])
        stopped = sum(own_stop(parse(m)) for m in g["metadata"])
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
    return [Figure("gap-vs-time", data, lambda path, d=data: _ttq_plots().gap_vs_time(d, path), len(timed))]


def _ttq_plots():
    """The gap-against-time drawing, shared with the time-to-quality study's figures."""
    from gtspbench.publish import time_to_quality_plots

    return time_to_quality_plots
