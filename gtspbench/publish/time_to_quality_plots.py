"""The time-to-quality figures (matplotlib, PNG), apart from the tables so that they need no
plotting backend: gap against time per family, and performance profiles per limit.  Each is
drawn from its sidecar's data alone, so `gtspbench rebuild --check` covers every drawn point."""

from __future__ import annotations

import io
import textwrap
from pathlib import Path
from typing import Any, cast

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from gtspbench.analysis.tables import STALE_MARK
from gtspbench.publish.plots import performance_profile, save_figure, solver_colours

_MARKERS = "s^vDPX*<>"
CONSTRUCTION_SHARE = 0.5  # a point is hollow when at least this share of its tours is construction
_LINTHRESH = 0.1  # symlog: 0.1% apart from 1% apart from 30%

CURVE_NOTE = (
    "Bands and bars: 95% BCa bootstrap interval of the mean gap over instances.  A line "
    "is drawn only at limits where every instance had a tour.  Hollow circles: at least "
    "half of the tours at that limit are only the solver's construction tour (no search "
    "ran, or its first round did not finish)."
)
POINTS_NOTE = "Neural points: each setting's own median time per instance, net of core waits."
PAPER_NOTE = (
    "Star: the paper's MMFL, its mean Obj over its own 30 draws relative to our mean "
    "reference on these instances (different draws, so not a gap), at its Time / 30 on "
    "a GPU: a throughput over its dataset, not a latency."
)


def _frame(text: str) -> pd.DataFrame:
    return pd.read_csv(io.StringIO(text)) if text.strip() else pd.DataFrame()


def _limits(values: list[float], log: bool) -> tuple[float, float]:
    """Axis limits that hold every value with a margin (symlog y: a margin below 0 too)."""
    lo, hi = min(values), max(values)
    if log:
        return lo / 1.6, hi * 1.6
    bottom = min(-0.03, lo * 1.5 - 0.03) if lo <= 0 else min(-0.03, lo / 1.5)
    return bottom, max(hi * 2.5, 2 * _LINTHRESH)  # symlog: x2.5 is a marker's height at 30%


def gap_vs_time(data: dict[str, Any], path: Path) -> Path:
    """Mean gap (%) against time per instance (log x, symlog y) for one family: a line with a
    bootstrap band per anytime solver, a point with an interval per neural setting, the paper's
    MMFL as a star at its Obj relative to our reference; notes below for what the lines hide."""
    cur, pts, paper = _frame(data["curve"]), _frame(data["points"]), _frame(data["paper"])
    notes = (
        [*data.get("notes", []), CURVE_NOTE]
        + ([POINTS_NOTE] if len(pts) else [])
        + ([PAPER_NOTE] if len(paper) else [])
    )
    wrapped = [line for n in notes for line in textwrap.wrap(n, 150)]
    fig, ax = plt.subplots(figsize=(10, 4.6))
    xs, ys = [], []
    colours = solver_colours(cur["solver"]) if len(cur) else {}
    for solver, g in cur.groupby("solver") if len(cur) else []:
        mark = STALE_MARK if _stale(g) else ""  # the notes say what it stands for
        g = g[g["tours"] == g["runs"]].sort_values("limit_s")
        if g.empty:
            continue
        colour = colours[str(solver)]
        ax.plot(g["limit_s"], g["mean_gap"], "-", color=colour, lw=1.2, label=f"{solver}{mark}")
        band = g[g["gap_low"].notna()]
        ax.fill_between(band["limit_s"], band["gap_low"], band["gap_high"], color=colour, alpha=0.15, lw=0)
        hollow = g["construction_tours"] >= CONSTRUCTION_SHARE * g["tours"]
        ax.plot(g["limit_s"][~hollow], g["mean_gap"][~hollow], "o", ms=3.5, color=colour)
        ax.plot(g["limit_s"][hollow], g["mean_gap"][hollow], "o", ms=4.5, mfc="white", color=colour)
        xs += list(g["limit_s"])
        ys += list(g["mean_gap"]) + list(band["gap_low"]) + list(band["gap_high"])
    row: Any  # an itertuples row: a field per column, of that column's type
    for marker, row in zip(_MARKERS, pts.itertuples() if len(pts) else []):
        if pd.isna(row.mean_gap):
            continue
        err = None if pd.isna(row.gap_low) else [[row.mean_gap - row.gap_low], [row.gap_high - row.mean_gap]]
        ax.errorbar(
            [row.net_s_median],
            [row.mean_gap],
            yerr=err,
            fmt=marker,
            ms=7,
            color="black",
            capsize=2,
            lw=0.8,
            label=f"{row.solver}{STALE_MARK if getattr(row, 'stale', 0) else ''} ({row.device}, net of core waits)",
        )
        xs.append(row.net_s_median)
        ys += [row.mean_gap] + ([] if err is None else [row.gap_low, row.gap_high])
    for row in paper.itertuples() if len(paper) else []:
        ax.plot(
            [row.paper_s],
            [row.obj_vs_ref_pct],
            "*",
            ms=13,
            color="crimson",
            label="paper's MMFL: Obj vs our reference (different draws; GPU throughput)",
        )
        xs.append(row.paper_s)
        ys.append(row.obj_vs_ref_pct)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=_LINTHRESH)
    if xs:
        ax.set_xlim(*_limits(xs, log=True))
        ax.set_ylim(*_limits(ys, log=False))
    ax.set_xlabel(
        "time per instance (s): the wall limit, or a neural setting's median time"
        if len(pts)
        else "wall-clock limit per instance (s)"
    )
    ax.set_ylabel("mean gap to reference (%, symlog)")
    ax.set_title(f"{data['family']}: gap against time")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    # below the axes' labels; bbox_inches="tight" grows the PNG to hold it
    fig.text(0.01, -0.01, "\n".join(wrapped), fontsize=6.5, va="top", ha="left")
    return save_figure(fig, path)


def profile(data: dict[str, Any], path: Path, tau_max: float = 1.5) -> Path:
    """Dolan-More profiles of the anytime solvers, one panel per limit over its instances: a
    solver not run at a limit is left out of that panel; a run without a tour never counts."""
    runs = _frame(data["runs"])
    panels = {}
    for limit, g in runs.groupby("time_limit"):
        # a row per instance run at this limit; a tried solver without a tour has an empty cost
        costs = g.groupby(["family", "instance", "solver"])["cost"].min().unstack("solver")
        costs = costs.reindex(columns=sorted(set(g["solver"])))
        stale = {solver for solver, rows in g.groupby("solver") if _stale(rows)}
        costs.columns = [f"{s}{STALE_MARK}" if s in stale else s for s in costs.columns]
        panels[_limit_label(cast(float, limit))] = costs
    return performance_profile(panels, path, tau_max, unit="instances")


def _stale(rows: pd.DataFrame) -> bool:
    """Whether any run behind these sidecar rows is stale (a sidecar without the column: none)."""
    return "stale" in rows and bool(rows["stale"].fillna(0).astype(int).sum())


def _limit_label(seconds: float) -> str:
    return f"limit {seconds * 1000:g} ms" if seconds < 1 else f"limit {seconds:g} s"
