"""The figures of the benchmark as data: each :class:`Figure` holds the numbers it plots (kept
beside the PNG as a JSON sidecar, which `gtspbench rebuild --check` compares instead of pixels)
and draws itself on demand, so checking never needs a plotting backend.

Route maps per family and the performance profile come from the ``bench`` study's current
runs; gap against time from the ``anytime`` study's; the family figures from the committed
datasets (the generators' instances, checked by `gtspbench datasets verify`).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import pandas as pd

from gtspbench.datasets import load
from gtspbench.families import FAMILIES, ROBOTICS, SCALE_UP
from gtspbench.selection import with_tour

FAMILY_FIGURE_INDICES = (0, 1, 2)


def _plots():
    """The drawing module, imported only to draw (matplotlib is slow to import)."""
    from gtspbench import plots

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
    """A robot family's figure (racks, walls, headings: :mod:`gtspbench.site_figures`)."""
    insts = [load(family, i) for i in FAMILY_FIGURE_INDICES]
    data = {"family": family, "instances": [
        {"name": inst.name, "n": int(inst.n), "m": int(inst.m),
         "costs_sha256": hashlib.sha256(inst.costs.tobytes()).hexdigest()} for inst in insts]}

    def draw(path: Path, f: str = family) -> Path:
        from gtspbench.site_figures import robot_family_figure
        return robot_family_figure(f, path.parent, FAMILY_FIGURE_INDICES, path)
    return Figure(f"family-{family}", data, draw, 0)


def family_figures() -> list[Figure]:
    """Three instances of each family coloured by cluster; the data is what identifies them."""
    out = [_robot_figure(f) for f in ROBOTICS]
    for family in FAMILIES + SCALE_UP:
        insts = [load(family, i) for i in FAMILY_FIGURE_INDICES]  # the committed datasets
        data = {"family": family, "instances": [
            {"name": inst.name, "n": int(inst.n), "m": int(inst.m),
             "coords_sha256": hashlib.sha256(inst.coords.tobytes()).hexdigest(),
             "clusters": [int(c) for c in inst.cluster_of]} for inst in insts]}
        out.append(Figure(f"family-{family}", data,
                          lambda path, f=family, i=insts: _plots().family_figure(f, i, path), 0))
    return out


def route_maps(runs: pd.DataFrame) -> list[Figure]:
    """Each solver's best tour on instance 000 of each family (``runs``: the bench study's)."""
    ok = with_tour(runs)
    out = []
    for family in FAMILIES:
        rows = ok[(ok["family"] == family) & (ok["instance"] == f"{family}-000")]
        if rows.empty:
            continue
        best = {s: g.sort_values(["cost", "id"]).iloc[0] for s, g in rows.groupby("solver")}
        data = {"instance": f"{family}-000",
                "tours": {s: {"cost": float(r["cost"]), "tour": json.loads(r["tour"])}
                          for s, r in best.items()}}
        tours = {s: d["tour"] for s, d in data["tours"].items()}
        out.append(Figure(f"routes-{family}", data,
                          lambda path, f=family, t=tours: _plots().route_map(load(f, 0), t, path),
                          len(rows)))
    return out


def performance_profile(runs: pd.DataFrame) -> list[Figure]:
    """Dolan-More profile over every family instance (``runs``: the bench study's)."""
    ok = with_tour(runs)
    ok = ok[ok["family"].isin(FAMILIES)]
    if ok.empty:
        return []
    costs = ok.groupby(["family", "instance", "solver"])["cost"].mean().unstack("solver")
    data = {"solvers": list(costs.columns), "instances": [f"{f}/{i}" for f, i in costs.index],
            "costs": [[None if pd.isna(v) else float(v) for v in row] for row in costs.to_numpy()]}
    return [Figure("performance-profile", data,
                   lambda path: _plots().performance_profile(costs, path), len(ok))]


def gap_vs_time(runs: pd.DataFrame) -> list[Figure]:
    """Mean gap against the wall-clock limit (``runs``: the anytime study's, with gaps)."""
    timed = with_tour(runs)
    timed = timed[timed["budget"].str.startswith("t=")]
    if timed["time_limit"].nunique() < 2:
        return []
    gaps = timed[["solver", "time_limit", "gap"]]
    means = gaps.groupby(["solver", "time_limit"])["gap"].mean()
    data = {"mean_gap": [{"solver": s, "time_limit": float(t), "gap": float(g)}
                         for (s, t), g in means.items()]}
    return [Figure("gap-vs-time", data, lambda path: _plots().gap_vs_time(gaps, path), len(timed))]
