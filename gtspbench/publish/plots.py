"""Figures (matplotlib, PNG): family examples, route maps, performance profiles, gap and time
against n, per-instance gap distributions (gap against time:
:mod:`gtspbench.publish.time_to_quality_plots`).

Kept apart from the reports so that tables never need a plotting backend.
"""

from __future__ import annotations

import itertools
import textwrap
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

from gtspbench.instance import Instance
from gtspbench.instances.families import rule_doc

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

Colour = tuple[float, float, float, float]  # RGBA, as a colour map gives it


def save_figure(fig: Figure, path: Path, tight: bool = True) -> Path:
    """Write ``fig`` to ``path`` as a 110-dpi PNG and close it: every figure's one tail.
    ``tight`` crops the PNG to what is drawn, text outside the axes included."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight" if tight else None)
    plt.close(fig)
    return path


def coordinates(inst: Instance) -> np.ndarray:
    """``inst``'s coordinates: every instance drawn here has them."""
    if inst.coords is None:
        raise ValueError(f"{inst.name} has no coordinates to draw")
    return inst.coords


def _draw_clusters(ax: Axes, inst: Instance) -> None:
    cmap = plt.get_cmap("tab20")
    xy = coordinates(inst)
    for c, members in enumerate(inst.clusters):
        if inst.depot is not None and c == inst.cluster_of[inst.depot]:
            continue
        pts = xy[members]
        ax.scatter(pts[:, 0], pts[:, 1], s=14, color=cmap(c % 20), zorder=2)
    if inst.depot is not None:
        d = xy[inst.depot]
        ax.scatter([d[0]], [d[1]], marker="*", s=140, color="black", zorder=4, label="depot")
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def rule_title(family: str) -> tuple[str, str]:
    """The generator's rule as a one-line title (its first sentence) and the rest as a note."""
    rule = " ".join(rule_doc(family).split())
    head, sep, rest = rule.partition(". ")
    return head + ("." if sep else ""), rest


def titled(fig: Figure, family: str, width: int = 170) -> None:
    """The family's one-line title above the panels and the rest of its rule below them."""
    head, rest = rule_title(family)
    fig.suptitle(head if len(head) <= width else head[: width - 3] + "...", fontsize=9)
    fig.tight_layout()
    if rest:  # below the panels; bbox_inches="tight" grows the PNG to hold it
        fig.text(0.01, 0.0, textwrap.fill(rest, width), fontsize=7, va="top", ha="left")


def family_figure(family: str, instances: Sequence[Instance], path: Path) -> Path:
    """Instances of ``family`` coloured by cluster, with the generator's rule as title."""
    fig, axes = plt.subplots(1, len(instances), figsize=(4 * len(instances), 4.4))
    coords = np.vstack([coordinates(inst) for inst in instances])
    lo, hi = coords.min(axis=0), coords.max(axis=0)
    pad = 0.04 * (hi - lo)
    for ax, inst in zip(np.atleast_1d(axes), instances):
        _draw_clusters(ax, inst)
        # the same limits in every panel: equal boxes, so the titles stand on one line
        ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
        ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
        sizes = inst.cluster_sizes[1:]
        ax.set_title(f"{inst.name}: m={inst.m - 1}, sizes {sizes.min()}-{sizes.max()}", fontsize=9)
    titled(fig, family)
    return save_figure(fig, path)


def route_map(inst: Instance, data: dict[str, Any], path: Path, cols: int = 4) -> Path:
    """One panel per distinct tour (``data``: :func:`gtspbench.publish.figures.route_maps`' sidecar),
    titled with the solvers that found it, its cost and gap; the visited vertex of each cluster
    is a large dot (hollow, and the line dashed, where the tour is only a construction)."""
    panels = data["panels"]
    cols = max(1, min(cols, len(panels)))
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.8 * cols, 4.0 * rows), squeeze=False)
    cmap = plt.get_cmap("tab20")
    xy = coordinates(inst)
    for ax, panel in zip(axes.flat, panels):
        _draw_clusters(ax, inst)
        tour = [int(v) for v in panel["tour"]]
        t = np.asarray(tour + [tour[0]])
        built = bool(panel["construction"])
        ax.plot(xy[t, 0], xy[t, 1], "--" if built else "-", color="0.25", lw=1.1, zorder=3)
        colours = [cmap(int(inst.cluster_of[v]) % 20) for v in tour]
        ax.scatter(
            xy[tour, 0],
            xy[tour, 1],
            s=46,
            zorder=5,
            linewidths=1.0,
            edgecolors=colours if built else "black",
            facecolors="white" if built else colours,
        )
        names = " = ".join(panel["solvers"])
        ax.set_title(
            textwrap.fill(
                f"{names}: {panel['cost']:.4g}, gap {panel['gap']:.2f}%" + (" (construction)" if built else ""), 48
            ),
            fontsize=8,
        )
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.suptitle(
        f"{data['instance']}: {len(panels)} distinct best tours (large dots: the vertex visited in each cluster)",
        fontsize=10,
    )
    fig.tight_layout()
    return save_figure(fig, path, tight=False)


def profile_axes(ax: Axes, costs: pd.DataFrame, tau_max: float, colours: dict[str, Colour]) -> None:
    """One Dolan-More profile on ``ax``: for each solver (column), the share of rows on which
    its cost is within a factor tau of the row's best; a missing cost never counts (a solver
    not tried on these rows must not be a column)."""
    taus = np.linspace(1.0, tau_max, 400)
    if costs.empty:
        return
    ratios = costs.div(costs.min(axis=1), axis=0)
    for solver in sorted(costs.columns):
        r = np.nan_to_num(ratios[solver].to_numpy(), nan=np.inf)
        ax.step(taus, [(r <= t).mean() for t in taus], where="post", label=solver, color=colours.get(solver))
    ax.set_xlim(1.0 - 0.01 * (tau_max - 1), tau_max)
    ax.set_ylim(-0.03, 1.03)  # a share of 0 or 1 stays inside the frame
    ax.grid(alpha=0.3)


def solver_colours(solvers: Iterable[str]) -> dict[str, Colour]:
    """One fixed colour per solver name (sorted), so panels and figures agree."""
    cmap = plt.get_cmap("tab10")
    return {s: cmap(i % 10) for i, s in enumerate(sorted(set(solvers)))}


def performance_profile(
    panels: dict[str, pd.DataFrame], path: Path, tau_max: float = 1.2, unit: str = "instances"
) -> Path:
    """Dolan-More profiles, one panel per budget (``panels``: budget label -> costs, a column
    per solver tried under that budget, a row per instance)."""
    k = max(len(panels), 1)
    cols = min(k, 4)
    rows = -(-k // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.0 * rows), squeeze=False)
    colours = solver_colours(c for costs in panels.values() for c in costs.columns)
    for ax, (label, costs) in zip(axes.flat, panels.items()):
        profile_axes(ax, costs, tau_max, colours)
        ax.set_title(f"{label}: {len(costs)} {unit}", fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.supxlabel("tau (cost / best cost of the row)", fontsize=9)
    fig.supylabel(f"share of {unit} within tau", fontsize=9)
    handles: dict[str, Artist] = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.tight_layout()
    fig.legend(list(handles.values()), list(handles), fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    return save_figure(fig, path)


_MARKERS = "osD^vP<>Xh*"
GAP_LINTHRESH = 0.1  # symlog gaps: linear below 0.1 %, so 0 and 0.5 % stay apart from 30 %


def _notes_below(fig: Figure, notes: Sequence[str], width: int = 160) -> None:
    """``notes`` wrapped below the panels; bbox_inches="tight" grows the PNG to hold them."""
    lines = [line for note in notes for line in textwrap.wrap(note, width)]
    if lines:
        fig.text(0.01, -0.01, "\n".join(lines), fontsize=6.5, va="top", ha="left")


def _log_limits(values: Sequence[float], margin: float = 1.35) -> tuple[float, float]:
    """Log-axis limits that hold every value with a margin of a marker or more."""
    return min(values) / margin, max(values) * margin


def _gap_limits(values: Sequence[float]) -> tuple[float, float]:
    """Symlog gap limits that hold every value, a gap of 0 included, with a margin."""
    return -0.3 * GAP_LINTHRESH, max(max(values, default=0.0) * 1.6, 2 * GAP_LINTHRESH)


def gap_vs_n(data: dict[str, Any], path: Path) -> Path:
    """Mean gap (bars: its 95% interval) and mean CPU seconds per instance against n (log x;
    gap symlog, time log), a line per row (``data``: :func:`gtspbench.publish.figures.gap_vs_n`'s
    sidecar); a point counting stale runs is hollow."""
    fig, (gap_ax, time_ax) = plt.subplots(1, 2, figsize=(12, 4.6))
    colours = solver_colours(r["row"] for r in data["rows"])
    ns, gaps, times = [], [], []
    stale_drawn = False
    for marker, row in zip(itertools.cycle(_MARKERS), data["rows"]):
        colour = colours[row["row"]]
        pts = row["points"]
        for ax, key in ((gap_ax, "mean_gap"), (time_ax, "mean_cpu_s")):
            # a time of 0 s (below the clock's resolution) has no place on a log axis: the notes say so
            drawn = [p for p in pts if p[key] is not None and (ax is gap_ax or p[key] > 0)]
            ax.plot([p["n"] for p in drawn], [p[key] for p in drawn], "-", color=colour, lw=1.0)
            for hollow in (False, True):
                mine = [p for p in drawn if (p["stale"] > 0) == hollow]
                if mine:
                    ax.plot(
                        [p["n"] for p in mine],
                        [p[key] for p in mine],
                        marker,
                        ms=5,
                        color=colour,
                        mfc="white" if hollow else colour,
                    )
                    stale_drawn |= hollow
        bars = [p for p in pts if p["gap_low"] is not None]
        if bars:
            gap_ax.errorbar(
                [p["n"] for p in bars],
                [p["mean_gap"] for p in bars],
                yerr=[[p["mean_gap"] - p["gap_low"] for p in bars], [p["gap_high"] - p["mean_gap"] for p in bars]],
                fmt="none",
                ecolor=colour,
                elinewidth=0.8,
                capsize=2,
            )
        ns += [p["n"] for p in pts]
        gaps += [v for p in pts for v in (p["mean_gap"], p["gap_low"], p["gap_high"]) if v is not None]
        times += [p["mean_cpu_s"] for p in pts if p["mean_cpu_s"] is not None and p["mean_cpu_s"] > 0]
    ticks = sorted(set(ns))
    for ax in (gap_ax, time_ax):
        ax.set_xscale("log")
        if ticks:
            ax.set_xlim(*_log_limits(ticks, 1.25))
        ax.set_xticks(ticks, [str(n) for n in ticks])
        ax.minorticks_off()
        ax.set_xlabel("n (points besides the depot; m = n / 5 clusters)")
        ax.grid(alpha=0.3, which="both")
    gap_ax.set_yscale("symlog", linthresh=GAP_LINTHRESH)
    gap_ax.set_ylim(*_gap_limits(gaps))
    gap_ax.set_ylabel("mean gap to reference (%, symlog)")
    gap_ax.set_title("gap (bars: 95% BCa interval over instances)", fontsize=9)
    time_ax.set_yscale("log")
    if times:
        time_ax.set_ylim(*_log_limits(times))
    time_ax.set_ylabel("mean CPU seconds per instance (log)")
    time_ax.set_title("time", fontsize=9)
    fig.suptitle("Gap and time against n on the scale families", fontsize=10)
    handles: list[Artist] = [
        Line2D([], [], color=colours[row["row"]], marker=marker, ms=5, lw=1.0)
        for marker, row in zip(itertools.cycle(_MARKERS), data["rows"])
    ]
    labels = [row["row"] for row in data["rows"]]
    if stale_drawn:
        handles.append(Line2D([], [], ls="none", marker="o", color="0.3", mfc="white"))
        labels.append("hollow: counts stale runs")
    fig.tight_layout()
    fig.legend(handles, labels, fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    _notes_below(fig, data["notes"])
    return save_figure(fig, path)


def _jitter(count: int, width: float = 0.3) -> np.ndarray:
    """Deterministic offsets in [-width, width] for ``count`` dots on one row (golden-ratio
    sequence: evenly spread, the same on every drawing)."""
    return width * (2 * ((np.arange(count) * 0.6180339887) % 1.0) - 1)


def gap_distributions(data: dict[str, Any], path: Path, cols: int = 4) -> Path:
    """One panel per family (``data``: :func:`gtspbench.publish.figures.gap_distributions`'
    sidecar): per row, a box of its per-instance gaps (quartiles, whiskers at 1.5 IQR) and every
    instance as a dot (hollow where the row's runs there are stale); symlog gap axis."""
    panels = data["families"]
    rows = data["rows"]
    cols = max(1, min(cols, len(panels)))
    nrows = -(-len(panels) // cols)
    height = max(2.4, 0.26 * len(rows) + 0.9)
    fig, axes = plt.subplots(nrows, cols, figsize=(3.6 * cols, height * nrows), squeeze=False, sharey=True)
    colours = solver_colours(rows)
    at = {row: i for i, row in enumerate(rows)}
    for ax, panel in zip(axes.flat, panels):
        values: list[float] = []
        for cell in panel["rows"]:
            y = at[cell["row"]]
            gaps = [g for g in cell["gaps"] if g is not None]
            missing = len(cell["gaps"]) - len(gaps)
            if missing:  # inside the frame, at its right edge
                ax.text(
                    0.98,
                    y,
                    f"no tour: {missing}",
                    transform=ax.get_yaxis_transform(),
                    fontsize=6,
                    va="center",
                    ha="right",
                )
            if not gaps:
                continue
            colour = colours[cell["row"]]
            ax.boxplot(
                gaps,
                positions=[y],
                orientation="horizontal",
                widths=0.6,
                showfliers=False,
                manage_ticks=False,
                medianprops={"color": colour},
                boxprops={"color": "0.45"},
                whiskerprops={"color": "0.45"},
                capprops={"color": "0.45"},
            )
            hollow = cell["stale"] > 0
            ax.scatter(
                gaps,
                y + _jitter(len(gaps)),
                s=7,
                linewidths=0.6,
                zorder=3,
                edgecolors=colour,
                facecolors="none" if hollow else colour,
            )
            values += gaps
        ax.set_xscale("symlog", linthresh=GAP_LINTHRESH)
        ax.set_xlim(*_gap_limits(values))
        ax.set_title(panel["title"], fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3, axis="x")
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    axes[0, 0].set_yticks(range(len(rows)), rows)
    axes[0, 0].set_ylim(len(rows) - 0.5, -0.5)  # the first row on top
    fig.supxlabel("gap to reference (%, symlog): one dot per instance, its mean over seeds", fontsize=9)
    fig.tight_layout()
    # above the panels' titles; bbox_inches="tight" grows the PNG to hold it
    fig.suptitle("Per-instance gaps per family (box: quartiles, whiskers at 1.5 IQR)", fontsize=10, y=1.01)
    _notes_below(fig, data["notes"])
    return save_figure(fig, path)
