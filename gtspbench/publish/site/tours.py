"""Per-instance pages' data: which instances get a page, each solver's best stored tour there
(checked again: validated against the instance, cost recomputed), and its drawing as SVG.

The set is bounded so the site stays small: the first :data:`FAMILY_INDICES` instances of every
generated family and the GTSPLIB files of at most :data:`GTSPLIB_MAX_VERTICES` vertices with
coordinates.  A drawing shows one marker per cluster (the vertex the tour visits there, coloured
by cluster) over every vertex drawn faint, so a reader sees which vertex each cluster gave.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from html import escape

import numpy as np
import pandas as pd

from gtspbench.analysis.selection import with_tour
from gtspbench.errors import GtspbenchError
from gtspbench.instance import Instance
from gtspbench.instances.collections import GTSPLIB
from gtspbench.publish.export import _Instances
from gtspbench.store import decoded

FAMILY_INDICES = 3  # instances 000-002 of every generated family
GTSPLIB_MAX_VERTICES = 200
VIEW = 400.0  # SVG user units of the longer side
COST_RTOL = 1e-9


@dataclass(frozen=True)
class DrawnTour:
    solver: str
    budget: str
    seed: int
    status: str
    cost: float
    gap: float
    lower_bound: float | None
    tour: list[int]


def page_instances(runs: pd.DataFrame) -> list[tuple[str, str]]:
    """(family, instance) of every per-instance page, sorted: the first instances of each
    family and the small GTSPLIB files that ``runs`` holds."""
    keys = runs[["family", "instance", "n"]].drop_duplicates(["family", "instance"])
    chosen = []
    for family, name, n in keys.itertuples(index=False):
        if family == GTSPLIB:
            if n <= GTSPLIB_MAX_VERTICES:
                chosen.append((family, name))
        elif name[len(family) + 1 :].isdigit() and int(name[len(family) + 1 :]) < FAMILY_INDICES:
            chosen.append((family, name))
    return sorted(chosen)


def load_instances(keys: list[tuple[str, str]]) -> dict[tuple[str, str], Instance]:
    """The instances of ``keys`` with coordinates (a page without them has nothing to draw)."""
    loader = _Instances()
    out = {}
    for key in keys:
        inst = loader.get(*key)
        if inst is not None and inst.coords is not None:
            out[key] = inst
    return out


def best_tours(runs: pd.DataFrame, instance: Instance) -> list[DrawnTour]:
    """Per solver label, its shortest stored tour on ``instance`` (ties: the first stored),
    re-validated and re-costed: a stored cost that is not the tour's is refused."""
    out = []
    ok = with_tour(runs)
    for solver, grp in ok.groupby("solver"):
        r = grp.sort_values(["cost", "id"]).iloc[0]
        tour = instance.validate(decoded(r["tour"]))
        cost = instance.tour_cost(tour)
        if not math.isclose(cost, float(r["cost"]), rel_tol=COST_RTOL, abs_tol=1e-12):
            raise GtspbenchError(
                f"{instance.name}: {solver}'s stored cost {r['cost']!r} is not its tour's cost {cost:.12g}"
            )
        bound = r["lower_bound"]
        out.append(
            DrawnTour(
                str(solver),
                str(r["budget"]),
                int(r["seed"]),
                str(r["status"]),
                cost,
                float(r["gap"]),
                None if pd.isna(bound) else float(bound),
                [int(v) for v in instance.canonical(tour)],
            )
        )
    return sorted(out, key=lambda t: (t.cost, t.solver))


def _scaled(coords: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Coordinates mapped into the view (y up), with the view's width and height."""
    xy = np.asarray(coords, dtype=float)[:, :2]
    low, span = xy.min(axis=0), np.ptp(xy, axis=0)
    scale = VIEW / max(float(span.max()), 1e-12)
    pad = 0.04 * VIEW
    out = (xy - low) * scale + pad
    width, height = float(span[0] * scale + 2 * pad), float(span[1] * scale + 2 * pad)
    out[:, 1] = height - out[:, 1]
    return out, width, height


def _hue(cluster: int) -> int:
    return (cluster * 137) % 360  # the golden angle: neighbouring clusters get distant hues


def tour_svg(instance: Instance, tour: list[int], label: str) -> str:
    """The tour over the instance: every vertex faint, the tour's edges, one marker per
    cluster (``circle.visit``; the depot's is larger)."""
    assert instance.coords is not None  # load_instances keeps only instances with coordinates
    xy, width, height = _scaled(instance.coords)
    faint = "".join(f"M{x:.1f} {y:.1f}h0" for x, y in xy)
    path = " ".join(f"{xy[v, 0]:.1f},{xy[v, 1]:.1f}" for v in tour)
    marks = []
    for v in tour:
        depot = instance.depot is not None and v == instance.depot
        marks.append(
            f'<circle class="visit{" depot" if depot else ""}" data-cluster="{int(instance.cluster_of[v])}" '
            f'cx="{xy[v, 0]:.1f}" cy="{xy[v, 1]:.1f}" r="{5 if depot else 3.2}" '
            f'fill="hsl({_hue(int(instance.cluster_of[v]))},70%,42%)"/>'
        )
    return (
        f'<svg class="tour" viewBox="0 0 {width:.1f} {height:.1f}" role="img" aria-label="{escape(label)}">'
        f'<path class="vertices" d="{faint}"/>'
        f'<polygon class="edges" points="{path}"/>' + "".join(marks) + "</svg>"
    )
