"""Figures (matplotlib, PNG): family examples, route maps, performance profiles, gap vs time.

Kept apart from the reports so that tables never need a plotting backend.
"""
from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from gtspbench.families import rule_doc  # noqa: E402
from gtspbench.instance import Instance  # noqa: E402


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


def family_figure(family: str, instances: Sequence[Instance], path: Path) -> Path:
    """Instances of ``family`` coloured by cluster, with the generator's rule as title."""
    fig, axes = plt.subplots(1, len(instances), figsize=(4 * len(instances), 4.4))
    for ax, inst in zip(np.atleast_1d(axes), instances):
        _draw_clusters(ax, inst)
        sizes = inst.cluster_sizes[1:]
        ax.set_title(f"{inst.name}: m={inst.m - 1}, sizes {sizes.min()}-{sizes.max()}", fontsize=9)
    rule = " ".join(rule_doc(family).split())
    fig.suptitle(textwrap.fill(rule, 150), fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def route_map(inst: Instance, tours: dict[str, Sequence[int]], path: Path) -> Path:
    """Each solver's tour on one instance, side by side (the paper's route maps)."""
    k = max(len(tours), 1)
    fig, axes = plt.subplots(1, k, figsize=(3.6 * k, 3.9), squeeze=False)
    for ax, (label, tour) in zip(axes[0], tours.items()):
        _draw_clusters(ax, inst)
        t = np.asarray(tour + [tour[0]])
        ax.plot(inst.coords[t, 0], inst.coords[t, 1], "-", color="0.25", lw=1.1, zorder=3)
        ax.set_title(f"{label}: {inst.tour_cost(tour):.3f}", fontsize=9)
    fig.suptitle(inst.name, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def performance_profile(costs: pd.DataFrame, path: Path, tau_max: float = 1.2,
                        unit: str = "instances") -> Path:
    """Dolan-More profile: for each solver (column), the share of rows (instances, or
    (instance, limit) pairs: ``unit``) on which its cost is within a factor tau of the row's
    best; a missing cost never counts."""
    taus = np.linspace(1.0, tau_max, 400)
    fig, ax = plt.subplots(figsize=(6, 4))
    if not costs.empty:
        ratios = costs.div(costs.min(axis=1), axis=0)
        for solver in costs.columns:
            r = np.nan_to_num(ratios[solver].to_numpy(), nan=np.inf)
            ax.step(taus, [(r <= t).mean() for t in taus], where="post", label=solver)
    ax.set_xlabel("tau (cost / best cost of the row)")
    ax.set_ylabel(f"share of {unit} within tau")
    ax.set_title(f"Performance profile over {len(costs)} {unit}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def gap_vs_time(gaps: pd.DataFrame, path: Path) -> Path:
    """Mean gap (%) against the time limit for anytime solvers: ``gaps`` has columns solver,
    time_limit, gap."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for solver, grp in gaps.groupby("solver"):
        g = grp.groupby("time_limit")["gap"].mean()
        ax.plot(g.index, g.values, "o-", label=solver)
    ax.set_xscale("log")
    ax.set_xlabel("time limit per instance (s)")
    ax.set_ylabel("mean gap to reference (%)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
