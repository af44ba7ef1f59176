"""Certified bounds on the true gap where the exact solver proved a lower bound but no optimum.

With OPT unknown but LB <= OPT <= Ref, a cost's true gap (Obj - OPT) / OPT is at most
(Obj - LB) / LB; the reference itself is within (Ref - LB) / LB of the optimum.
"""

from __future__ import annotations

import pandas as pd


def bound_gaps(refs: pd.DataFrame) -> pd.DataFrame:
    """Per (family, instance) with a lower bound and no certificate: ``bound_gap`` (%),
    100 (Ref - LB) / LB."""
    open_ = refs[~refs["certified"].astype(bool) & refs["lower_bound"].notna() & (refs["lower_bound"] > 0)]
    return open_.assign(bound_gap=100.0 * (open_["ref"] - open_["lower_bound"]) / open_["lower_bound"])


def certified_true_gap(runs: pd.DataFrame, refs: pd.DataFrame) -> pd.Series:
    """Per run: a certified upper bound on its true gap (%), 100 (cost - B) / B with B the
    certified optimum or else the best proven lower bound (NaN where there is neither)."""
    bound = refs["ref"].where(refs["certified"].astype(bool), refs["lower_bound"])
    b = runs.join(bound.rename("_bound"), on=["family", "instance"])["_bound"]
    return 100.0 * (runs["cost"] - b) / b


def bound_note(refs: pd.DataFrame, families: tuple[str, ...]) -> str | None:
    """One table note per family whose references are not all certified: how many are, and how
    far the uncertified ones may lie above the optimum (None if all are certified)."""
    sub = refs[refs.index.get_level_values("family").isin(families)]
    parts = []
    for fam in families:
        if fam not in sub.index.get_level_values("family"):
            continue
        fr = sub.xs(fam, level="family")
        certified = int(fr["certified"].astype(bool).sum())
        if certified == len(fr):
            continue
        bg = bound_gaps(fr)["bound_gap"]
        text = f"{fam}: {certified}/{len(fr)} certified"
        if len(bg):
            text += (
                f", {len(bg)} with an exact lower bound only (Ref at most {bg.mean():.2f}% "
                f"above the optimum on average, {bg.max():.2f}% at most)"
            )
        if len(fr) - certified - len(bg):
            text += f", {len(fr) - certified - len(bg)} with no bound"
        parts.append(text)
    if not parts:
        return None
    return (
        "Certified bounds (LB <= optimum <= Ref, from `exact`): "
        + "; ".join(parts)
        + ". A Gap to such a Ref understates the true gap by at most that amount: "
        "true gap <= (1 + Gap)(1 + bound gap) - 1."
    )


def bound_table(runs: pd.DataFrame, refs: pd.DataFrame, families: tuple[str, ...]) -> pd.DataFrame:
    """Rows: solvers; columns: families; cells: the mean over instances of the certified bound
    on the true gap (%), over the instances where a bound exists (count in brackets)."""
    ok = runs[runs["family"].isin(families) & runs["cost"].notna()]
    ok = ok.assign(bound=certified_true_gap(ok, refs))
    ok = ok[ok["bound"].notna()]
    if ok.empty:
        return pd.DataFrame()
    cells = ok.groupby(["solver", "family"]).agg(mean=("bound", "mean"), count=("instance", "nunique"))
    text = cells.apply(lambda r: f"{r['mean']:.2f} ({int(r['count'])})", axis=1).unstack("family")
    order = list(dict.fromkeys(ok.sort_values("id")["solver"]))
    return text.reindex(index=order, columns=[f for f in families if f in text.columns]).fillna("-")


def bound_markdown(runs: pd.DataFrame, refs: pd.DataFrame, families: tuple[str, ...]) -> str:
    """The bound table as Markdown (empty when no instance has a bound)."""
    table = bound_table(runs, refs, families)
    if table.empty:
        return ""
    lines = [
        "",
        "**Certified upper bound on the mean true gap (%)**: 100 (Obj - B) / B with B the "
        "certified optimum or the exact solver's lower bound (instances with a bound in brackets).",
        "",
        "| Algorithm | " + " | ".join(table.columns) + " |",
        "|" + "---|" * (len(table.columns) + 1),
    ]
    lines += ["| " + " | ".join([row] + list(table.loc[row])) + " |" for row in table.index]
    return "\n".join(lines) + "\n"
