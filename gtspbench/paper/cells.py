"""The MMFL paper's result tables, read from its LaTeX source (never retyped by hand).

Tables 1-3 give, per algorithm and family, Obj / Gap / Time; the ablation table gives MMFL's
Obj / Time and, for "w/o Multimodal Fusion" and "w/o Image Encoder", Obj / Gap / Time.  Beside
the cells: the paper's title and set-up sentences (hardware, test-set size, training budget), and its
internal inconsistencies, found by rule (a Gap that does not follow from its own Obj cells, a
sentence whose numbers are not in the column it names).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from gtspbench.errors import FormatError
from gtspbench.instances.families import GROUP_SIZE, GROUPING, SCALE
from gtspbench.paths import REPO_ROOT

PAPER_SOURCE = REPO_ROOT.parent / "shared" / "paper" / "000_b51a00d96dcc154c.txt"

# paper algorithm row -> gtspbench solver
SOLVER_OF = {"LKH": "lkh", "OR-Tools": "ortools", "MA": "memetic", "ALNS": "alns", "POMO": "pomo", "MMFL": "mmfl"}
# ablation column -> gtspbench solver
ABLATION_OF = {"MMFL": "mmfl", "w/o Multimodal Fusion": "mmfl-nofusion", "w/o Image Encoder": "pomo"}
_TABLE_FAMILIES = {"table:gtsp-comparison": SCALE, "table:instance-types": GROUPING, "table:group-size": GROUP_SIZE}
_ABLATION_ROWS = dict(
    zip(
        [
            "$n=20, c=4$",
            "$n=50, c=10$",
            "$n=100, c=20$",
            "$n=150, c=30$",
            "$n=200, c=40$",
            "Random",
            "Proximity",
            "Density",
            "Hybrid",
            "Uniform",
            "Small",
            "Large",
            "Mixed",
        ],
        SCALE + GROUPING + GROUP_SIZE,
    )
)


def _rows(source: str, label: str, path: Path) -> list[list[str]]:
    """The data rows (between \\midrule and \\bottomrule) of the table labelled ``label``."""
    end = source.find(f"\\label{{{label}}}")
    if end < 0:
        raise FormatError(str(path), None, f"no table labelled {label}")
    start = source.rfind("\\begin{tabular}", 0, end)
    body = source[start:end]
    body = body[body.find("\\midrule") : body.rfind("\\bottomrule")]
    rows = []
    for line in body.split("\\\\"):
        line = line.replace("\\midrule", "").strip()
        if line:
            cells = [re.sub(r"\\textbf\{\s*([^}]*?)\s*\}", r"\1", c).strip() for c in line.split("&")]
            rows.append(cells)
    return rows


def _number(text: str) -> float:
    return float(text)


def _half_unit(text: str) -> float:
    """Half the last printed digit of a cell: the paper's rounding error (``1.13`` -> 0.005)."""
    decimals = len(text.strip().split(".")[1]) if "." in text else 0
    return 0.5 * 10.0**-decimals


def paper_tables(path: Path = PAPER_SOURCE) -> pd.DataFrame:
    """Long table: family, solver, obj, gap, time (the paper's Time: CPU s per dataset)."""
    source = Path(path).read_text()
    out = []
    for label, families in _TABLE_FAMILIES.items():
        for cells in _rows(source, label, path):
            algo, values = cells[0], cells[1:]
            for i, fam in enumerate(families):
                texts = values[3 * i : 3 * i + 3]
                obj, gap, time = (_number(v) for v in texts)
                out.append(
                    {
                        "family": fam,
                        "solver": SOLVER_OF[algo],
                        "paper_algorithm": algo,
                        "obj": obj,
                        "gap": gap,
                        "time": time,
                        "table": label,
                        "obj_half_unit": _half_unit(texts[0]),
                        "gap_half_unit": _half_unit(texts[1]),
                    }
                )
    return pd.DataFrame(out)


def paper_ablation(path: Path = PAPER_SOURCE) -> pd.DataFrame:
    """Long table: family, solver (mmfl, mmfl-nofusion, pomo), paper_algorithm (the column),
    obj, gap (vs MMFL; NaN for MMFL, which prints none: an empty cell is not a zero), time."""
    source = Path(path).read_text()
    out = []
    columns = (("MMFL", 0, None, 1), ("w/o Multimodal Fusion", 2, 3, 4), ("w/o Image Encoder", 5, 6, 7))
    for cells in _rows(source, "ablation", path):
        fam, texts = _ABLATION_ROWS[cells[0]], cells[1:]
        for algo, obj, gap, time in columns:
            out.append(
                {
                    "family": fam,
                    "solver": ABLATION_OF[algo],
                    "paper_algorithm": algo,
                    "obj": _number(texts[obj]),
                    "gap": np.nan if gap is None else _number(texts[gap]),
                    "time": _number(texts[time]),
                    "table": "ablation",
                    "obj_half_unit": _half_unit(texts[obj]),
                    "gap_half_unit": np.nan if gap is None else _half_unit(texts[gap]),
                }
            )
    return pd.DataFrame(out)


def _sentence(source: str, pattern: str, path: Path) -> re.Match[str]:
    found = re.search(pattern, source)
    if found is None:
        raise FormatError(str(path), None, f"no sentence matching {pattern!r}")
    return found


def paper_title(path: Path = PAPER_SOURCE) -> str:
    """The paper's title, from its ``\\title{...}`` (line breaks and runs of spaces as one space)."""
    source = Path(path).read_text()
    return " ".join(_sentence(source, r"\\title\{([^}]+)\}", path).group(1).split())


def paper_hardware(path: Path = PAPER_SOURCE) -> str:
    """The machine the paper ran every method on, in its words."""
    source = Path(path).read_text()
    return _sentence(source, r"executed on a machine equipped with (?:an? )?([^.]+)\.", path).group(1)


def paper_test_instances(path: Path = PAPER_SOURCE) -> int:
    """Instances per family in the paper's test sets."""
    source = Path(path).read_text()
    return int(_sentence(source, r"we generate (\d+) GTSP instances", path).group(1))


def paper_training_budget(path: Path = PAPER_SOURCE) -> tuple[int, int]:
    """The paper's training budget as it states it: (epochs, instances per epoch)."""
    source = Path(path).read_text()
    epochs = int(_sentence(source, r"trained for (\d+) epochs", path).group(1))
    per_epoch = int(_sentence(source, r"Each epoch processes ([\d,]+) instances", path).group(1).replace(",", ""))
    return epochs, per_epoch


def paper_training_instances(path: Path = PAPER_SOURCE) -> int:
    """Training instances of the paper's models: epochs x instances per epoch (200 x 100,000)."""
    epochs, per_epoch = paper_training_budget(path)
    return epochs * per_epoch


def implied_gap_range(obj: float, best: float, half_unit: float) -> tuple[float, float]:
    """The Gap % that ``(obj - best) / best`` can take when both were rounded by ``half_unit``."""
    low = max(0.0, 100 * (obj - best - 2 * half_unit) / (best + half_unit))
    high = 100 * (obj - best + 2 * half_unit) / (best - half_unit)
    return low, high


def gap_inconsistencies(cells: pd.DataFrame) -> pd.DataFrame:
    """The cells whose printed Gap cannot follow from the printed Obj cells, after rounding.
    Tables 1-3: Gap to the best Obj of the same column (the paper's definition); ablation: Gap
    to the MMFL Obj of the same row.  Columns: table, family, paper_algorithm, obj, best, gap,
    implied_low, implied_high."""
    rows = []
    for (table, fam), grp in cells.groupby(["table", "family"], sort=False):
        best = grp.loc[grp["solver"] == "mmfl", "obj"].iloc[0] if table == "ablation" else grp["obj"].min()
        for _, c in grp.iterrows():
            low, high = implied_gap_range(c["obj"], best, c["obj_half_unit"])
            if c["gap"] + c["gap_half_unit"] < low or c["gap"] - c["gap_half_unit"] > high:
                rows.append(
                    {
                        "table": table,
                        "family": fam,
                        "paper_algorithm": c["paper_algorithm"],
                        "obj": c["obj"],
                        "best": best,
                        "gap": c["gap"],
                        "implied_low": low,
                        "implied_high": high,
                    }
                )
    return pd.DataFrame(
        rows, columns=["table", "family", "paper_algorithm", "obj", "best", "gap", "implied_low", "implied_high"]
    )


_ABLATION_RANGE = r"Without the ([A-Za-z ]+?), performance gaps range from ([\d.]+)\\% to ([\d.]+)\\%"
_ABLATION_MAX = r"removing the ([A-Za-z ]+?) module causes[^(]*\(up to ([\d.]+)\\%"


def ablation_text_claims(path: Path = PAPER_SOURCE) -> pd.DataFrame:
    """The ablation paragraph's Gap figures against the table's columns.  Columns: variant (the
    column the sentence names), claim (its words), claimed_low/claimed_high (NaN low for "up
    to"), column_low/column_high (range of the named column's nonzero Gaps), matches (bool),
    matching_column (the column whose range the figures fit, if another)."""
    source = Path(path).read_text()
    table = paper_ablation(path)
    gaps = {algo: grp["gap"][grp["gap"] > 0] for algo, grp in table.groupby("paper_algorithm") if algo != "MMFL"}
    claims = []
    found = _sentence(source, _ABLATION_RANGE, path)
    claims.append((f"w/o {found.group(1)}", found.group(0), float(found.group(2)), float(found.group(3))))
    found = _sentence(source, _ABLATION_MAX, path)
    claims.append((f"w/o {found.group(1)}", found.group(0), float("nan"), float(found.group(2))))

    def fits(col: pd.Series, low: float, high: float) -> bool:
        return bool(col.max() == high and (low != low or low in set(col)))

    rows = []
    for variant, words, low, high in claims:
        if variant not in gaps:
            raise FormatError(str(path), None, f"the ablation sentence names {variant!r}, not a column")
        col = gaps[variant]
        others = [str(v) for v, g in gaps.items() if v != variant and fits(g, low, high)]
        rows.append(
            {
                "variant": variant,
                "claim": words.replace("\\%", "%"),
                "claimed_low": low,
                "claimed_high": high,
                "column_low": col.min(),
                "column_high": col.max(),
                "matches": fits(col, low, high),
                "matching_column": ", ".join(others),
            }
        )
    return pd.DataFrame(rows)


def pomo_against_ablation(path: Path = PAPER_SOURCE) -> pd.DataFrame:
    """The paper's POMO row (Tables 1-3) beside its "w/o Image Encoder" column (ablation), both
    of which gtspbench runs as ``pomo``: per family, the two Obj / Gap / Time and which differ."""
    tables = paper_tables(path)
    pomo = tables[tables["solver"] == "pomo"].set_index("family")
    abl = paper_ablation(path)
    wo = abl[abl["paper_algorithm"] == "w/o Image Encoder"].set_index("family")
    out = pd.DataFrame(
        {f"{m}_{side}": frame[m] for m in ("obj", "gap", "time") for side, frame in (("pomo", pomo), ("wo_image", wo))}
    ).reindex(wo.index)
    for m in ("obj", "gap", "time"):
        out[f"{m}_differs"] = out[f"{m}_pomo"] != out[f"{m}_wo_image"]
    return out
