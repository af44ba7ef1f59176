"""Figures of the robot families: three instances each, clusters coloured, with
the racks (warehouse), walls (indoor) and headings (dubins) drawn from the generator's site.
Kept apart from :mod:`gtspbench.publish.plots`, which draws the paper's families and the results."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Rectangle

from gtspbench.instances.families import site
from gtspbench.instances.generators import Site
from gtspbench.publish.plots import save_figure, titled


def _draw_site(ax: Axes, s: Site) -> None:
    cmap = plt.get_cmap("tab20")
    for x0, y0, x1, y1 in s.racks:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="0.8", edgecolor="0.5", lw=0.5))
    for x0, y0, x1, y1 in s.walls:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="black", edgecolor="none"))
    for c in range(1, int(s.cluster_of.max()) + 1):
        members = np.flatnonzero(s.cluster_of == c)
        xy = s.coords[members]
        colour = cmap(c % 20)
        if s.headings is not None:  # a dot per target, a tick per heading
            r = 0.03 * float(np.ptp(s.coords[:, 0]))
            h = s.headings[members]
            ax.quiver(
                xy[:, 0],
                xy[:, 1],
                np.cos(h) * r,
                np.sin(h) * r,
                color=colour,
                angles="xy",
                scale_units="xy",
                scale=1,
                width=0.003,
                zorder=2,
            )
        ax.scatter(xy[:, 0], xy[:, 1], s=12, color=colour, zorder=3)
    ax.scatter([s.coords[0, 0]], [s.coords[0, 1]], marker="*", s=160, color="red", zorder=4)
    if s.headings is not None:  # the depot's one heading
        r = 0.06 * float(np.ptp(s.coords[:, 0]))
        ax.annotate(
            "",
            xy=s.coords[0] + r * np.array([np.cos(s.headings[0]), np.sin(s.headings[0])]),
            xytext=s.coords[0],
            arrowprops={"arrowstyle": "->", "color": "red", "lw": 1.5},
            zorder=4,
        )
    ax.set_aspect("equal", adjustable="datalim")  # equal boxes: panel titles on one line
    ax.autoscale_view()
    ax.set_xlabel("m", fontsize=8)
    ax.tick_params(labelsize=7)


def _title(family: str, index: int, s: Site) -> str:
    sizes = np.bincount(s.cluster_of)[1:]
    extra = f", radius {s.meta['turning_radius_m']:.1f} m" if "turning_radius_m" in s.meta else ""
    return f"{family}-{index:03d}: n={len(s.cluster_of) - 1}, m={len(sizes)}, sizes {sizes.min()}-{sizes.max()}{extra}"


def robot_family_figure(
    family: str, out_dir: Path, indices: Sequence[int] = (0, 1, 2), path: Path | None = None
) -> Path:
    """Three sites of the robot family ``family`` with their obstacles, depot as a red star
    (written to ``path``, default ``out_dir/family-<family>.png``)."""
    sites = [site(family, i) for i in indices]
    # panels shaped like the sites, so equal-aspect boxes leave little blank margin
    aspect = max(float(np.ptp(s.coords[:, 1]) / max(np.ptp(s.coords[:, 0]), 1e-9)) for s in sites)
    fig, axes = plt.subplots(1, len(indices), figsize=(5.2 * len(indices), 1.4 + 5.2 * min(aspect, 1.5)))
    for ax, i, s in zip(np.atleast_1d(axes), indices, sites):
        _draw_site(ax, s)
        ax.set_title(_title(family, i, s), fontsize=8)
    titled(fig, family, 190)
    return save_figure(fig, path or out_dir / f"family-{family}.png")
