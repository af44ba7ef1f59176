"""The paper's tables from the store: Table 1 (scale), Table 2 (grouping), Table 3 (group size).

One row per solver (per budget, when a solver ran under several), per family: Obj (mean tour
length), Gap (mean %, to the reference: the best stored cost, certified where the exact solver
proved it), Time (total CPU seconds over the dataset, as the paper) and t/inst (mean CPU
seconds per instance), and how many instances have a valid tour.  Written as CSV, LaTeX
(booktabs, the paper's column layout) and Markdown.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from gtspbench.best_known import GTSPLIB_BEST_KNOWN
from gtspbench.environment import environment_notes
from gtspbench.families import GROUP_SIZE, GROUPING, SCALE
from gtspbench.references import TOUR_STATUSES, references, with_gaps
from gtspbench.store import Store


@dataclass(frozen=True)
class TableSpec:
    key: str
    caption: str
    families: tuple[str, ...]


TABLES = (
    TableSpec("table1_scale", "Comparison of algorithms on GTSP with various problem sizes.", SCALE),
    TableSpec("table2_grouping", "Performance on different GTSP instance types (n=100).", GROUPING),
    TableSpec("table3_group_size", "Performance on GTSP with varying group sizes (n=100).", GROUP_SIZE),
)
FAMILY_TITLES = {
    "n20-m4": "$n{=}20,\\,m{=}4$", "n50-m10": "$n{=}50,\\,m{=}10$",
    "n100-m20": "$n{=}100,\\,m{=}20$", "n150-m30": "$n{=}150,\\,m{=}30$",
    "n200-m40": "$n{=}200,\\,m{=}40$",
}
GAP_REFERENCE = "reference"
GAP_PAPER = "paper"
GAP_NOTES = {
    GAP_REFERENCE: "Gap: mean over instances of 100 (Obj - Ref) / Ref, Ref = best cost any "
                   "gtspbench solver stored for the instance ({certified} of {total} references "
                   "certified optimal by `exact`).",
    GAP_PAPER: "Gap (paper's definition): 100 (Obj - Best) / Best with Best the best mean Obj "
               "in the same column of this table; not comparable across tables.",
}


def latest_configuration(runs: pd.DataFrame) -> pd.DataFrame:
    """For each (solver label, budget), only the runs of its most recent configuration (code
    fingerprint, version, options): tables never mix an old solver with its successor.
    References still use every stored tour, old ones included: any valid tour bounds the optimum."""
    if runs.empty:
        return runs
    latest = runs.sort_values("id").groupby(["solver", "budget"])["config_hash"].last()
    keep = runs.set_index(["solver", "budget"]).index.map(latest.to_dict().get) == runs["config_hash"]
    return runs[keep]


def select_sweep(runs: pd.DataFrame, sweep) -> pd.DataFrame:
    """Only the runs a sweep configuration asks for: its (solver label, budget) pairs, so that
    exploratory runs in a shared store (other budgets, option variants) stay out of the tables."""
    pairs = {(spec.label, (spec.budget or b).label) for spec in sweep.solvers
             for b in ([spec.budget] if spec.budget else sweep.budgets)}
    keep = [(s, b) in pairs for s, b in zip(runs["solver"], runs["budget"])]
    return runs[keep]


def row_labels(runs: pd.DataFrame) -> pd.Series:
    """A solver's label, with its budget appended when it ran under several budgets."""
    budgets = runs.groupby("solver")["budget"].nunique()
    multi = runs["solver"].map(budgets) > 1
    return runs["solver"].where(~multi, runs["solver"] + " [" + runs["budget"] + "]")


def summarise(runs: pd.DataFrame, families: tuple[str, ...], gap: str = GAP_REFERENCE) -> pd.DataFrame:
    """Rows: solvers; columns (family, metric) with metric in Obj, Gap, Time, t/inst, solved."""
    runs = runs[runs["family"].isin(families)].copy()
    if runs.empty:
        return pd.DataFrame()
    runs["row"] = row_labels(runs)
    order = list(dict.fromkeys(runs.sort_values("id")["row"]))
    total = runs.groupby("family")["instance"].nunique()
    cells = {}
    for (row, fam), grp in runs.groupby(["row", "family"]):
        ok = grp[grp["status"].isin(TOUR_STATUSES) & grp["cost"].notna()]
        seeds = max(grp["seed"].nunique(), 1)
        cells[(row, fam)] = {
            "Obj": ok["cost"].mean() if len(ok) else np.nan,
            "Gap": ok["gap"].mean() if len(ok) else np.nan,
            "Time": grp["cpu_s"].sum() / seeds,
            "t/inst": grp["cpu_s"].mean(),
            "solved": f"{ok['instance'].nunique()}/{total[fam]}",
        }
    cols = pd.MultiIndex.from_product([[f for f in families if f in total.index],
                                       ["Obj", "Gap", "Time", "t/inst", "solved"]])
    table = pd.DataFrame(index=order, columns=cols, dtype=object)
    for (row, fam), vals in cells.items():
        for metric, value in vals.items():
            table.loc[row, (fam, metric)] = value
    if gap == GAP_PAPER:  # to the best mean Obj among the rows that solved every instance
        for fam in table.columns.get_level_values(0).unique():
            obj = pd.to_numeric(table[(fam, "Obj")])
            best = obj[[_complete(table, r, fam) for r in table.index]].min()
            table[(fam, "Gap")] = 100.0 * (obj - best) / best
    return table


def _is_best(table: pd.DataFrame, fam: str, metric: str) -> pd.Series:
    """Best in the column among the rows that solved every instance (the only fair ones)."""
    complete = pd.Series([_complete(table, r, fam) for r in table.index], index=table.index)
    vals = pd.to_numeric(table[(fam, metric)]).where(complete)
    return pd.Series(np.isclose(vals, vals.min(), rtol=1e-9, atol=1e-9), index=table.index) & vals.notna()


def _fmt(value, digits: int) -> str:
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "-"
    return f"{value:.{digits}f}"


def _complete(table: pd.DataFrame, row: str, fam: str) -> bool:
    """Whether ``row`` has a valid tour on every instance of ``fam`` (False: no runs there)."""
    cell = table.loc[row, (fam, "solved")]
    if not isinstance(cell, str):
        return False
    done, total = cell.split("/")
    return done == total


def to_markdown(table: pd.DataFrame, caption: str, notes: list[str]) -> str:
    fams = list(table.columns.get_level_values(0).unique())
    head = ["Algorithm"] + [f"{f} {m}" for f in fams for m in ("Obj", "Gap %", "Time s", "t/inst s")]
    lines = [f"**{caption}**", "", "| " + " | ".join(head) + " |",
             "|" + "---|" * len(head)]
    for row in table.index:
        cells = [row]
        for f in fams:
            for metric, digits in (("Obj", 3), ("Gap", 2), ("Time", 2), ("t/inst", 3)):
                text = _fmt(table.loc[row, (f, metric)], digits)
                if metric in ("Obj", "Gap") and _is_best(table, f, metric)[row]:
                    text = f"**{text}**"
                if metric == "Obj" and not _complete(table, row, f) and isinstance(table.loc[row, (f, "solved")], str):
                    text += f" ({table.loc[row, (f, 'solved')]})"
                cells.append(text)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines + [""] + [f"- {n}" for n in notes]) + "\n"


def to_latex(table: pd.DataFrame, caption: str, notes: list[str], label: str) -> str:
    fams = list(table.columns.get_level_values(0).unique())
    k = len(fams)
    out = ["\\begin{table}[t]", "  \\centering", f"  \\caption{{{caption}}}",
           "  \\setlength{\\tabcolsep}{4pt}", "  \\resizebox{\\linewidth}{!}{",
           f"  \\begin{{tabular}}{{c *{{{k}}}{{ccc}}}}", "    \\toprule",
           "    \\multirow{2}{*}{Algorithm}"]
    out += [f"      & \\multicolumn{{3}}{{c}}{{{FAMILY_TITLES.get(f, f.capitalize())}}}" for f in fams]
    out[-1] += " \\\\"
    out.append("    " + "".join(f"\\cmidrule(lr){{{2 + 3 * i}-{4 + 3 * i}}}" for i in range(k)))
    out.append("    " + " ".join("& Obj. & Gap & Time" for _ in fams) + " \\\\")
    out.append("    \\midrule")
    for row in table.index:
        cells = [row.replace("_", "\\_")]
        for f in fams:
            for metric, digits in (("Obj", 3), ("Gap", 2), ("Time", 2)):
                text = _fmt(table.loc[row, (f, metric)], digits)
                if metric in ("Obj", "Gap") and _is_best(table, f, metric)[row]:
                    text = f"\\textbf{{{text}}}"
                if metric == "Obj" and not _complete(table, row, f):
                    text += "$^\\dagger$"
                cells.append(text)
        out.append("    " + " & ".join(cells) + " \\\\")
    out += ["    \\bottomrule", "  \\end{tabular}}", f"  \\label{{{label}}}", "\\end{table}"]
    out += ["% " + n.replace("%", "\\%") for n in notes]
    return "\n".join(out) + "\n"


def budget_notes(runs: pd.DataFrame) -> list[str]:
    per_row = runs.assign(row=row_labels(runs)).groupby("row")["budget"].first()
    text = "; ".join(f"{r}: {b}" for r, b in per_row.items())
    return [f"Budgets per run (t = wall-clock limit, tpc = seconds per cluster, w = work limit): {text}."]


def machine_notes(runs: pd.DataFrame) -> list[str]:
    machines = {m for m in runs["machine"].dropna()}
    cpus = sorted({json.loads(m).get("cpu", "?") for m in machines})
    hosts = sorted({json.loads(m).get("host", "?") for m in machines})
    note = f"Hardware: {', '.join(cpus)} ({len(hosts)} host{'s' if len(hosts) != 1 else ''})."
    if len(cpus) > 1:
        note += " This table mixes machines: times are not comparable across rows."
    return [note] + environment_notes(runs)


def write_tables(store: Store, out_dir: Path, gap: str = GAP_REFERENCE, sweep=None) -> list[Path]:
    """Write Tables 1-3 as CSV, LaTeX and Markdown (only ``sweep``'s runs when given); returns
    the files written.  References always use every stored tour."""
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = store.runs()
    if runs.empty:
        return []
    refs = references(runs)
    runs = with_gaps(latest_configuration(runs if sweep is None else select_sweep(runs, sweep)), refs)
    written = []
    for spec in TABLES:
        sub = runs[runs["family"].isin(spec.families)]
        table = summarise(sub, spec.families, gap)
        if table.empty:
            continue
        fam_refs = refs[refs.index.get_level_values("family").isin(spec.families)]
        notes = [GAP_NOTES[gap].format(certified=int(fam_refs["certified"].sum()),
                                       total=len(fam_refs)),
                 "Obj: mean tour length over the instances with a valid tour; an entry marked "
                 "with a count (Markdown) or a dagger (LaTeX) misses some instances. "
                 "Time: total CPU seconds over the dataset; t/inst: mean CPU seconds per instance."]
        notes += budget_notes(sub) + machine_notes(sub)
        base = out_dir / spec.key
        flat = table.copy()
        flat.columns = [f"{f}|{m}" for f, m in table.columns]
        flat.index.name = "solver"
        flat.to_csv(base.with_suffix(".csv"))
        base.with_suffix(".md").write_text(to_markdown(table, spec.caption, notes))
        base.with_suffix(".tex").write_text(to_latex(table, spec.caption, notes, f"table:{spec.key}"))
        written += [base.with_suffix(s) for s in (".csv", ".md", ".tex")]
    return written


ABLATION_SOLVERS = ("mmfl", "mmfl-nofusion", "pomo")


def ablation_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Rows: the 13 families; columns (variant, Obj/Gap/Time): the paper's ablation layout with
    Gap to the reference (not to MMFL: the reference is the best any solver stored)."""
    fams = SCALE + GROUPING + GROUP_SIZE
    sub = runs[runs["solver"].isin(ABLATION_SOLVERS) & runs["family"].isin(fams)]
    if sub.empty:
        return pd.DataFrame()
    ok = sub[sub["status"].isin(TOUR_STATUSES) & sub["cost"].notna()]
    stats = ok.groupby(["family", "solver"]).agg(Obj=("cost", "mean"), Gap=("gap", "mean"))
    stats["Time"] = sub.groupby(["family", "solver"])["cpu_s"].sum() / sub.groupby(
        ["family", "solver"])["seed"].nunique()
    present = [s for s in ABLATION_SOLVERS if s in set(sub["solver"])]
    cols = pd.MultiIndex.from_product([present, ["Obj", "Gap", "Time"]])
    table = pd.DataFrame(index=[f for f in fams if f in set(sub["family"])], columns=cols, dtype=float)
    for (fam, solver), row in stats.iterrows():
        for metric in ("Obj", "Gap", "Time"):
            table.loc[fam, (solver, metric)] = row[metric]
    return table


def gtsplib_table(runs: pd.DataFrame, refs: pd.DataFrame) -> pd.DataFrame:
    """One row per GTSPLIB instance: reference, certified, bound, the published best known
    (:mod:`gtspbench.best_known`, where there is one), and per solver cost/gap/time (means
    over seeds)."""
    sub = runs[runs["family"] == "gtsplib"]
    if sub.empty:
        return pd.DataFrame()
    sub = sub.assign(row=row_labels(sub))
    ok = sub[sub["status"].isin(TOUR_STATUSES) & sub["cost"].notna()]
    base = sub.groupby("instance").agg(n=("n", "first"), m=("m", "first"))
    r = refs.xs("gtsplib", level="family")
    base["ref"] = r["ref"]
    base["certified"] = r["certified"]
    base["lower_bound"] = r["lower_bound"]
    base["best_known"] = base.index.map(GTSPLIB_BEST_KNOWN).astype(float)
    for label in dict.fromkeys(sub.sort_values("id")["row"]):
        g = ok[ok["row"] == label].groupby("instance")
        base[f"{label}|cost"] = g["cost"].mean()
        base[f"{label}|gap"] = g["gap"].mean()
        base[f"{label}|time"] = sub[sub["row"] == label].groupby("instance")["cpu_s"].mean()
    return base.sort_values(["n", "m"])


def _best_known_note(table: pd.DataFrame) -> str:
    """How the references compare with the published best-known costs."""
    known = table[table["best_known"].notna()]
    below = known[known["ref"] < known["best_known"] - 1e-9]
    above = known[known["ref"] > known["best_known"] + 1e-9]
    text = (f"Best known: GLNS's published best-known cost (gtspbench.best_known), for "
            f"{len(known)} of {len(table)} instances; the reference equals it on "
            f"{len(known) - len(below) - len(above)}")
    if len(above):
        text += f", is above it on {len(above)} ({', '.join(above.index)})"
    if len(below):
        text += f", and BELOW it on {len(below)} ({', '.join(below.index)}): check these tours"
    return text + "."


def _write_all(base: Path, table: pd.DataFrame, md: str, tex: str) -> list[Path]:
    flat = table.copy()
    if isinstance(flat.columns, pd.MultiIndex):
        flat.columns = [f"{a}|{b}" for a, b in flat.columns]
    flat.to_csv(base.with_suffix(".csv"))
    base.with_suffix(".md").write_text(md)
    base.with_suffix(".tex").write_text(tex)
    return [base.with_suffix(s) for s in (".csv", ".md", ".tex")]


def write_extra_tables(store: Store, out_dir: Path, sweep=None) -> list[Path]:
    """The ablation table and the GTSPLIB table (CSV, Markdown, LaTeX)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = store.runs()
    if runs.empty:
        return []
    refs = references(runs)
    runs = with_gaps(latest_configuration(runs if sweep is None else select_sweep(runs, sweep)), refs)
    written: list[Path] = []
    abl = ablation_table(runs)
    if not abl.empty:
        variants = list(abl.columns.get_level_values(0).unique())
        head = ["Instances"] + [f"{v} {m}" for v in variants for m in ("Obj", "Gap %", "Time s")]
        md = ["**Ablation study (Gap to the reference, not to MMFL).**", "",
              "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        tex = ["\\begin{table}[htbp]", "  \\centering", "  \\caption{Ablation study.}",
               f"  \\begin{{tabular}}{{c *{{{3 * len(variants)}}}{{c}}}}", "    \\toprule",
               "    Instances " + "".join(f"& \\multicolumn{{3}}{{c}}{{{v}}} " for v in variants) + "\\\\",
               "    " + " ".join("& Obj. & Gap & Time" for _ in variants) + " \\\\", "    \\midrule"]
        for fam in abl.index:
            vals = [_fmt(abl.loc[fam, (v, m)], d) for v in variants for m, d in (("Obj", 3), ("Gap", 2), ("Time", 2))]
            md.append("| " + " | ".join([fam] + vals) + " |")
            tex.append("    " + " & ".join([fam] + vals) + " \\\\")
        tex += ["    \\bottomrule", "  \\end{tabular}", "  \\label{table:ablation}", "\\end{table}"]
        notes = budget_notes(runs[runs["solver"].isin(variants)]) + machine_notes(runs[runs["solver"].isin(variants)])
        written += _write_all(out_dir / "table4_ablation", abl, "\n".join(md + [""] + [f"- {n}" for n in notes]) + "\n",
                              "\n".join(tex + ["% " + n for n in notes]) + "\n")
    gl = gtsplib_table(runs, refs)
    if not gl.empty:
        solvers = list(dict.fromkeys(c.split("|")[0] for c in gl.columns if "|" in c))
        head = (["instance", "n", "m", "ref", "certified", "best known"]
                + [f"{s} {k}" for s in solvers for k in ("cost", "gap %", "time s")])
        md = ["**GTSPLIB instances.**", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        tex = ["\\begin{longtable}{l r r r c r " + "r r r " * len(solvers) + "}", "  \\toprule",
               "  " + " & ".join(h.replace("%", "\\%") for h in head) + " \\\\", "  \\midrule"]
        for inst, row in gl.iterrows():
            ref_digits = 0 if float(row["ref"]).is_integer() else 3
            vals = [inst, str(int(row["n"])), str(int(row["m"])), _fmt(row["ref"], ref_digits),
                    "yes" if bool(row["certified"]) else "no", _fmt(row["best_known"], 0)]
            for s in solvers:
                vals += [_fmt(row[f"{s}|cost"], 0), _fmt(row[f"{s}|gap"], 2), _fmt(row[f"{s}|time"], 2)]
            md.append("| " + " | ".join(vals) + " |")
            tex.append("  " + " & ".join(vals) + " \\\\")
        tex += ["  \\bottomrule", "\\end{longtable}"]
        notes = [_best_known_note(gl)] + budget_notes(runs[runs["family"] == "gtsplib"]) \
            + machine_notes(runs[runs["family"] == "gtsplib"])
        written += _write_all(out_dir / "gtsplib", gl, "\n".join(md + [""] + [f"- {n}" for n in notes]) + "\n",
                              "\n".join(tex + ["% " + n for n in notes]) + "\n")
    return written
