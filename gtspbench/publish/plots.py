"""Figures (matplotlib, PNG): family examples, route maps, performance profiles (gap against
time: :mod:`gtspbench.publish.time_to_quality_plots`).

Kept apart from the reports so that tables never need a plotting backend.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from gtspbench.instance import Instance
from gtspbench.instances.families import rule_doc


def _draw_clusters(ax, inst: Instance) -> None:
    cmap = plt.get_cmap("tab20")
    for c, members in enumerate(inst.clusters):
        if inst.depot is not None and c == inst.cluster_of[inst.depot]:
            continue
        pts = inst.coords[members]
        ax.scatter(pts[:, 0], pts[:, 1], s=14, color=cmap(c % 20), zorder=2)
    if inst.depot is not None:
        d = inst.coords[inst.depot]
        ax.scatter([d[0]], [d[1]], marker="*", s=140, color="black", zorder=4, label="depot")
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def rule_title(family: str) -> tuple[str, str]:
    """The generator's rule as a one-line title (its first sentence) and the rest as a note."""
    rule = " ".join(rule_doc(family).split())
    head, sep, rest = rule.partition(". ")
    return head + ("." if sep else ""), rest


def titled(fig, family: str, width: int = 170) -> None:
    """The family's one-line title above the panels and the rest of its rule below them."""
    head, rest = rule_title(family)
    fig.suptitle(head if len(head) <= width else head[: width - 3] + "...", fontsize=9)
    fig.tight_layout()
    if rest:  # below the panels; bbox_inches="tight" grows the PNG to hold it
        fig.text(0.01, 0.0, textwrap.fill(rest, width), fontsize=7, va="top", ha="left")


def family_figure(family: str, instances: Sequence[Instance], path: Path) -> Path:
    """Instances of ``family`` coloured by cluster, with the generator's rule as title."""
    fig, axes = plt.subplots(1, len(instances), figsize=(4 * len(instances), 4.4))
    coords = np.vstack([inst.coords for inst in instances])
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
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def route_map(inst: Instance, data: dict, path: Path, cols: int = 4) -> Path:
    """One panel per distinct tour (``data``: :func:`gtspbench.publish.figures.route_maps`' sidecar),
    titled with the solvers that found it, its cost and gap; the visited vertex of each cluster
    is a large dot (hollow, and the line dashed, where the tour is only a construction)."""
    panels = data["panels"]
    cols = max(1, min(cols, len(panels)))
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.8 * cols, 4.0 * rows), squeeze=False)
    cmap = plt.get_cmap("tab20")
    for ax, panel in zip(axes.flat, panels):
        _draw_clusters(ax, inst)
        tour = [int(v) for v in panel["tour"]]
        t = np.asarray(tour + [tour[0]])
        built = bool(panel["construction"])
        ax.plot(inst.coords[t, 0], inst.coords[t, 1], "--" if built else "-", color="0.25", lw=1.1, zorder=3)
        colours = [cmap(int(inst.cluster_of[v]) % 20) for v in tour]
        ax.scatter(
            inst.coords[tour, 0],
            inst.coords[tour, 1],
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
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def profile_axes(ax, costs: pd.DataFrame, tau_max: float, colours: dict[str, object]) -> None:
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


def solver_colours(solvers) -> dict[str, object]:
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
    handles = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.tight_layout()
    fig.legend(list(handles.values()), list(handles), fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
