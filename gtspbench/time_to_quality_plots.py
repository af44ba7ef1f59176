"""The time-to-quality figures (matplotlib, PNG), apart from the tables so that they need no
plotting backend: gap against time per family, and a performance profile over the study."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

_MARKERS = "s^vDPX*<>"


def gap_vs_time(cur: pd.DataFrame, pts: pd.DataFrame, paper: pd.DataFrame, family: str,
                path: Path) -> Path:
    """Mean gap (%) against time per instance (log x): a line per anytime solver (a limit
    drawn only where every instance had a tour), a marked point per neural setting, the
    paper's MMFL as a star (its own gap definition, GPU time)."""
    fig, ax = plt.subplots(figsize=(9.5, 4.5))
    for solver, g in cur.groupby("solver"):
        g = g.sort_values("limit_s")
        full = g["tours"] == g["runs"]
        ax.plot(g["limit_s"].where(full), g["mean_gap"].where(full), "o-", ms=3, label=solver)
    for marker, row in zip(_MARKERS, pts.itertuples()):
        ax.plot(row.net_s_median, row.mean_gap, marker, ms=8, color="black", mfc="none",
                label=f"{row.solver} ({row.device}, net of core waits)")
    for row in paper.itertuples():
        ax.plot(row.paper_s, row.paper_gap, "*", ms=12, color="crimson",
                label="paper's MMFL (GPU; gap to its table's best)")
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=0.1)  # 0.1% apart from 1% apart from 30%
    ax.set_ylim(bottom=0)
    ax.set_xlabel("time per instance (s): the wall limit, or a neural setting's median time")
    ax.set_ylabel("mean gap to reference (%, symlog)")
    ax.set_title(f"{family}: gap against time")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def profile(runs: pd.DataFrame, path: Path, tau_max: float = 1.5) -> Path:
    """Dolan-More profile over every (instance, limit) of the anytime solvers: the share of
    pairs on which a solver's tour is within a factor tau of the best at that pair."""
    from gtspbench.plots import performance_profile

    timed = runs[(runs["kind"] == "anytime") & runs["time_limit"].notna()]
    costs = timed.pivot_table(index=["family", "instance", "time_limit"], columns="solver",
                              values="cost", aggfunc="min")
    return performance_profile(costs, path, tau_max, unit="(instance, limit) pairs")
