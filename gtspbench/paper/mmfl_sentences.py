"""The time-to-quality report's sentences about the paper's MMFL: at our MMFL's own measured
time per instance (a latency) and at the paper's Time / 30 (a throughput over its dataset, on
its GPU), the best classical solver's gap per family beside our MMFL's and the paper's, with
the paper's hardware and batch wording.  The metrics they quote:
:mod:`gtspbench.analysis.time_to_quality`; the report: :mod:`gtspbench.publish.time_to_quality`.
"""

from __future__ import annotations

import pandas as pd

from gtspbench.analysis.time_to_quality import CONSTRUCTION_MARK
from gtspbench.paper.cells import paper_tables

MMFL_POINT = "mmfl:greedy-x8"  # the paper's inference setting: greedy, x8 augmentation
PAPER_INSTANCES = 30  # the paper's Time is per dataset of 30 instances

NORMALISATION = (
    "Normalised times are seconds on the reference machine: measured seconds x the "
    "run's machine speed score (gtspbench/run/machine.py: the reference machine's "
    "calibration time over this machine's, for a fixed single-thread pure-Python "
    "workload; 1 = the reference machine).  The paper's GPU times cannot be "
    "normalised (its machine has no calibration) and are given as printed."
)
PAPER_TIME = (
    "the paper's Time is the total per test dataset of 30 instances (RTX 4080 Laptop "
    "GPU), so Time / 30 is a throughput over the dataset, not the latency of solving "
    "one instance"
)


def paper_mmfl() -> pd.DataFrame:
    """The paper's MMFL per family: its mean Obj, its gap (to the best row of its table) and
    its time per instance (its Time over 30 instances, RTX 4080 Laptop GPU)."""
    try:
        paper = paper_tables()
    except (OSError, ValueError):
        return pd.DataFrame(columns=["family", "paper_obj", "paper_gap", "paper_s"])
    mm = paper[paper["solver"] == "mmfl"]
    return pd.DataFrame(
        {
            "family": mm["family"],
            "paper_obj": mm["obj"],
            "paper_gap": mm["gap"],
            "paper_s": mm["time"] / PAPER_INSTANCES,
        }
    )


def paper_points(paper: pd.DataFrame, refs: pd.DataFrame) -> pd.DataFrame:
    """The paper's MMFL per family as a point the figures can draw honestly: its mean Obj (over
    its own 30 draws) relative to our mean reference on the report's instances
    (:func:`gtspbench.analysis.time_to_quality.reference_means`), in %.  Its printed gap is to
    the best row of its own table, so it is not a gap to our references."""
    cols = ["family", "paper_obj", "paper_gap", "paper_s", "mean_ref", "ref_instances", "obj_vs_ref_pct"]
    rows = []
    for r in paper.sort_values("family").itertuples():
        if r.family not in refs.index or not refs.loc[r.family, "mean_ref"] > 0:
            continue
        ref = refs.loc[r.family]
        rows.append(
            {
                "family": r.family,
                "paper_obj": r.paper_obj,
                "paper_gap": r.paper_gap,
                "paper_s": r.paper_s,
                "mean_ref": float(ref["mean_ref"]),
                "ref_instances": int(ref["instances"]),
                "obj_vs_ref_pct": 100 * (float(r.paper_obj) / float(ref["mean_ref"]) - 1),
            }
        )
    return pd.DataFrame(rows, columns=cols)


def _best_classical(cur: pd.DataFrame, fam: str, seconds: float) -> pd.Series | None:
    """The best anytime solver's row of ``cur`` at the largest limit <= ``seconds`` (all
    instances toured)."""
    g = cur[(cur["family"] == fam) & (cur["limit_s"] <= seconds * (1 + 1e-9)) & (cur["tours"] == cur["runs"])]
    if g.empty:
        return None
    return g[g["limit_s"] == g["limit_s"].max()].sort_values(["mean_gap", "solver"]).iloc[0]


def _ms(seconds: float) -> str:
    """A time as people write it: ``4.2 ms``, ``66 ms``, ``1.67 s``."""
    return f"{seconds:.3g} s" if seconds >= 1 else f"{seconds * 1000:.3g} ms"


def _gap_text(row: pd.Series) -> str:
    """``1.23% [0.50, 2.10]`` (95% bootstrap over instances), marked when some tours are only
    the solver's construction."""
    ci = "" if pd.isna(row["gap_low"]) else f" [{row['gap_low']:.2f}, {row['gap_high']:.2f}]"
    built = int(row.get("construction_tours", 0) or 0)
    mark = f" ({built} of {int(row['tours'])} tours only its construction {CONSTRUCTION_MARK})" if built else ""
    return f"{row['mean_gap']:.2f}%{ci}{mark}"


def _classical_text(best: pd.Series | None, lead: str) -> str:
    if best is None:
        return f"{lead} no classical solver has a tour on every instance"
    norm = "" if pd.isna(best["limit_ref_s"]) else f", {_ms(best['limit_ref_s'])} normalised"
    return (
        f"{lead} the best classical solver, {best['solver']} at a {_ms(best['limit_s'])} "
        f"limit{norm}, reaches {_gap_text(best)}"
    )


def answer(cur: pd.DataFrame, pts: pd.DataFrame, paper: pd.DataFrame, refs: pd.DataFrame | None = None) -> list[str]:
    """Generated sentences, one paragraph per family, from the report's curve ``cur`` and
    neural points ``pts`` (``refs``: the reference means of the report's runs, so every
    reference is on the instances its gaps are over)."""
    out = []
    for fam in sorted(cur["family"].unique()):
        ours = pts[(pts["family"] == fam) & (pts["solver"] == MMFL_POINT)]
        pap = paper[paper["family"] == fam]
        parts = []
        if len(ours) and not ours.iloc[0]["tours"]:  # refused every instance (dubins: asymmetric)
            parts.append(
                f"our MMFL ({MMFL_POINT}) has no tour: each of its {int(ours.iloc[0]['runs'])} runs ended without one"
            )
        elif len(ours):
            row = ours.iloc[0]
            t, wall = float(row["net_s_median"]), float(row["wall_s_median"])
            norm = "" if pd.isna(row["net_ref_s_median"]) else f", {_ms(row['net_ref_s_median'])} normalised"
            parts.append(
                f"our MMFL ({MMFL_POINT}, {row['device']}, {row['torch_threads']} torch "
                f"thread(s)) is a latency: one instance at a time, {_ms(t)} per "
                f"instance (median, net of waiting for a core{norm}; {_ms(wall)} of "
                f"wall time) for a mean gap of {_gap_text(row)}"
                + _classical_text(_best_classical(cur, fam, t), "; within that time")
            )
        if len(pap):
            ps = float(pap["paper_s"].iloc[0])
            parts.append(
                f"{PAPER_TIME}: at its {_ms(ps)} per instance"
                + _classical_text(_best_classical(cur, fam, ps), "")
                + _paper_mmfl_text(pap, None if refs is None or fam not in refs.index else refs.loc[fam])
            )
        if parts:
            out.append(f"- **{fam}**: " + "; ".join(parts) + ".")
    return out


def _paper_mmfl_text(pap: pd.DataFrame, ref: pd.Series | None) -> str:
    """The paper's MMFL beside our reference on the same instances as the gaps (its draws are
    not ours); its own gap is to the best row of its table."""
    obj, gap = float(pap["paper_obj"].iloc[0]), float(pap["paper_gap"].iloc[0])
    text = f"; the paper's MMFL mean Obj, {obj:g} on its own 30 draws (different draws from ours)"
    if ref is not None and ref["mean_ref"] > 0:
        above = 100 * (obj / ref["mean_ref"] - 1)
        text += (
            f", is {abs(above):.1f}% {'above' if above >= 0 else 'below'} our mean reference "
            f"{ref['mean_ref']:.4g} on the {int(ref['instances'])} instances the gaps here "
            f"are over ({ref['first']} to {ref['last']}, {int(ref['certified'])} certified "
            "optimal)"
        )
    return text + f"; its printed gap, {gap:.2f}%, is to the best row of its own table"
