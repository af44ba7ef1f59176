"""Learning curve of the trained models: validation gap to certified optima vs training instances.

The validation set of a size (:mod:`solvers.mmfl.validation`: 256 scale-family instances from seed
``VALIDATION_SEED + n``, drawn apart from the training stream and from the benchmark families)
is certified once with ``exact`` (``certify``: results/mmfl/validation-optima-nN-mM.csv).  Every
training log (committed ``checkpoints/*.log.csv`` and the logs of replaced models kept in
``checkpoints/history/``) records the mean greedy best-of-starts length on that set after each
epoch; its gap is mean length / mean optimum - 1 (the gap of the means, over the same 256
instances).  x is the training instances at the model's own size (a warm start's instances at a
smaller size are in the card and the CSV, not on x).  ``curve`` writes
results/mmfl/learning_curve.csv, _trend.csv and .png with, per variant and size, a
least-squares line of log(gap) on log(instances) through the second half of every training
stage (the points past the early drop of a cosine run), extrapolated to the paper's 20M
instances: an extrapolation, labelled so, not a result.

    python -m solvers.mmfl.learning_curve certify --size n20-m4
    python -m solvers.mmfl.learning_curve curve
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gtspbench.publish.artifacts import Artifact
from gtspbench.publish.figures import Figure
from gtspbench.publish.manifest import MMFL_CHECKPOINTS, MMFL_DIR
from solvers.mmfl.checkpoints import COMMITTED_DIR, read_card, training_budget
from solvers.mmfl.validation import RESULTS, mean_optimum, optima_path, parse_size, validation_instances

PAPER_INSTANCES = 20_000_000
CURVE_COMMAND = "python -m solvers.mmfl.learning_curve curve"


def certify(n: int, m: int, time_limit: float) -> int:
    """Certified optima of the validation set (``exact``, no warm-start store); rows that are
    already optimal in the CSV are kept, the others are solved again."""
    from gtspbench.registry import get
    from gtspbench.solver_api import Budget

    path = optima_path(n, m)
    rows = {}
    if path.exists():
        rows = {int(r["index"]): r for r in csv.DictReader(path.open()) if r["status"] == "optimal"}
    solver = get("exact")
    solver.warm_up()
    for inst in validation_instances(n, m):
        i = inst.source["index"]
        if i in rows:
            continue
        sol = solver.solve(inst, Budget(time_limit=time_limit), 0)
        rows[i] = {"index": i, "cost": f"{sol.cost:.9f}", "status": sol.status.value, "cpu_s": f"{sol.cpu_s:.3f}"}
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, ["index", "cost", "status", "cpu_s"])
        w.writeheader()
        w.writerows(rows[i] for i in sorted(rows))
    missing = [i for i, r in rows.items() if r["status"] != "optimal"]
    print(
        f"{path}: {len(rows) - len(missing)} of {len(rows)} optimal" + (f"; not proven: {missing}" if missing else "")
    )
    return 0 if not missing else 1


def log_sources(directory: Path = COMMITTED_DIR) -> list[tuple[Path, Path]]:
    """(card, training log) of every committed model and of every replaced one (history/)."""
    pairs = []
    for card in sorted(directory.glob("*.json")) + sorted((directory / "history").glob("*.json")):
        log = card.with_suffix(".log.csv")
        if log.exists():
            pairs.append((card, log))
    return pairs


def curve_rows(directory: Path = COMMITTED_DIR, optima: Path = RESULTS) -> list[dict]:
    """One row per logged validation with a certified reference: instances vs gap."""
    rows = []
    for card_path, log_path in log_sources(directory):
        card = read_card(card_path)
        n, m = int(card["n"]), int(card["m"])
        ref = mean_optimum(n, m, optima)
        if ref is None:
            continue
        budget = training_budget(card)
        own = f"n{n}-m{m}"
        before = sum(budget.values()) - int(card["instances_seen"])  # earlier stages, any size
        before_here = budget.get(own, 0) - int(card["instances_seen"])
        final = int(card["instances_seen"])
        for r in csv.DictReader(log_path.open()):
            seen = int(float(r["instances_seen"]))
            rows.append(
                {
                    "variant": card["variant"],
                    "size": own,
                    "stage": card_path.name,
                    "in_fit": int(seen > 0 and seen >= final / 2),
                    "instances_at_size": before_here + seen,
                    "instances_total": before + seen,
                    "val_len": float(r["val_len"]),
                    "mean_optimum": round(ref, 6),
                    "gap_pct": round(100 * (float(r["val_len"]) / ref - 1), 4),
                }
            )
    return sorted(rows, key=lambda r: (r["variant"], r["size"], r["instances_at_size"]))


def fit_trend(rows: list[dict]) -> tuple[float, float] | None:
    """(a, b) of log(gap) = a + b log(instances at size) over the rows marked ``in_fit``."""
    pts = [(r["instances_at_size"], r["gap_pct"]) for r in rows if r["in_fit"] and r["gap_pct"] > 0]
    if len({x for x, _ in pts}) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    b, a = np.polyfit(x, y, 1)
    return float(a), float(b)


@dataclass
class Curve:
    """The learning curve's two tables: points per (variant, size, epoch) and each stage's trend."""

    rows: list[dict]
    groups: dict[tuple[str, str], list[dict]]
    trends: list[dict]

    def csv_text(self) -> str:
        return _table(list(self.rows[0]), self.rows)

    def trend_text(self) -> str:
        return _table(TREND_FIELDS, self.trends)

    def plot(self, path: Path) -> Path:
        _plot(self.groups, self.trends, path)
        return path


TREND_FIELDS = ["variant", "size", "intercept_log", "slope_log", "extrapolated_gap_pct_at_20M"]


def _table(fields: list[str], records: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fields, lineterminator="\n")
    w.writeheader()
    w.writerows(records)
    return buf.getvalue()


def build_curve(directory: Path = COMMITTED_DIR, optima: Path = RESULTS) -> Curve | None:
    """The curve from the training logs and cards in ``directory`` and the certified optima in
    ``optima``; None when no log has a certified validation set."""
    rows = curve_rows(directory, optima)
    if not rows:
        return None
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["variant"], r["size"]), []).append(r)
    trends = []
    for (variant, size), rs in sorted(groups.items()):
        fit = fit_trend(rs)
        if fit is not None:
            a, b = fit
            trends.append(
                {
                    "variant": variant,
                    "size": size,
                    "intercept_log": round(a, 5),
                    "slope_log": round(b, 5),
                    "extrapolated_gap_pct_at_20M": round(math.exp(a + b * math.log(PAPER_INSTANCES)), 4),
                }
            )
    return Curve(rows, groups, trends)


def write_curve(out_dir: Path = RESULTS, directory: Path = COMMITTED_DIR) -> int:
    curve = build_curve(directory, out_dir)
    if curve is None:
        print("no training log has a certified validation reference; run `certify` first", file=sys.stderr)
        return 2
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path, trend_path = out_dir / "learning_curve.csv", out_dir / "learning_curve_trend.csv"
    csv_path.write_text(curve.csv_text())
    trend_path.write_text(curve.trend_text())
    curve.plot(out_dir / "learning_curve.png")
    print(f"wrote {csv_path}, {trend_path}, {out_dir / 'learning_curve.png'}")
    return 0


def artifacts(root: Path) -> tuple[list[Artifact], list[str]]:
    """``gtspbench rebuild``'s part of it (:mod:`solvers.mmfl.artifacts`): the curve's
    files under results/mmfl/ as :func:`write_curve` writes them, from the logs and cards under
    ``root``; with a note instead when no log has a certified validation set."""
    curve = build_curve(root / MMFL_CHECKPOINTS, root / MMFL_DIR)
    if curve is None:
        return [], [f"{MMFL_DIR}/learning_curve.*: no training log has a certified validation set"]
    fig = Figure("learning_curve", {}, curve.plot, 0)
    study = "mmfl (training logs)"
    return [
        Artifact(f"{MMFL_DIR}/learning_curve.csv", curve.csv_text(), study, CURVE_COMMAND, None, fig),
        Artifact(f"{MMFL_DIR}/learning_curve_trend.csv", curve.trend_text(), study, CURVE_COMMAND),
    ], []


def _plot(groups, trends, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted({s for _, s in groups}, key=lambda s: int(s.split("-")[0][1:]))
    fig, axes = plt.subplots(1, len(sizes), figsize=(7.5 * len(sizes), 4.8), squeeze=False)
    colours = {"mmfl": "C0", "mmfl-nofusion": "C1", "pomo": "C2"}
    for ax, size in zip(axes[0], sizes):
        for (variant, s), rs in sorted(groups.items()):
            if s != size:
                continue
            pts = [(r["instances_at_size"], r["gap_pct"]) for r in rs if r["instances_at_size"] > 0]
            ax.plot(*zip(*pts), "o-", color=colours.get(variant), ms=3, lw=1, label=variant)
        notes = []
        for t in trends:  # the fit only where measured: no band, so no line beyond the data
            if t["size"] != size:
                continue
            seen = [
                r["instances_at_size"]
                for (v, s), rs in groups.items()
                if (v, s) == (t["variant"], size)
                for r in rs
                if r["instances_at_size"] > 0
            ]
            if seen:
                xs = np.logspace(np.log10(min(seen)), np.log10(max(seen)), 50)
                ax.plot(
                    xs,
                    np.exp(t["intercept_log"] + t["slope_log"] * np.log(xs)),
                    "--",
                    color=colours.get(t["variant"]),
                    lw=0.8,
                    label=f"{t['variant']} log-log fit",
                )
            notes.append(
                f"{t['variant']}: the fit would give {t['extrapolated_gap_pct_at_20M']:.2g}% "
                "at the paper's 20M instances (not drawn: no interval)"
            )
        if notes:
            ax.text(0.0, -0.2, "\n".join(notes), transform=ax.transAxes, fontsize=6.5, va="top")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"training instances at {size} (warm starts at smaller sizes not counted)", fontsize=8)
        ax.set_ylabel("validation gap to certified optima, %")
        ax.set_title(f"{size}: 256 held-out instances, greedy, best of n/4 starts", fontsize=9)
        ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(True, which="both", lw=0.3)
    fig.suptitle("MMFL learning curves on this CPU (dashed: log-log fit over the measured range)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m solvers.mmfl.learning_curve", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    c = sub.add_parser("certify", help="certified optima of a size's validation set")
    c.add_argument("--size", type=parse_size, required=True)
    c.add_argument("--time-limit", type=float, default=120.0)
    sub.add_parser("curve", help="learning_curve.csv, _trend.csv and .png from the logs")
    args = ap.parse_args(argv)
    if args.command == "certify":
        t = time.perf_counter()
        n, m = args.size
        rc = certify(n, m, args.time_limit)
        print(f"{time.perf_counter() - t:.0f} s")
        return rc
    return write_curve()


if __name__ == "__main__":
    sys.exit(main())
