"""The ``gtspbench`` command: a thin layer over the library (run, report, datasets, solve,
solvers, train).  Bad arguments or input give one line on stderr and exit status 2."""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sqlite3
import sys
import textwrap
from collections.abc import Callable, Iterator
from contextlib import contextmanager, redirect_stdout
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

from gtspbench import registry
from gtspbench.errors import ConfigError, GtspbenchError
from gtspbench.run import stopping
from gtspbench.run.file_paths import input_file, output_file, output_folder
from gtspbench.run.limits import MAX_COUNT, MAX_SECONDS, MAX_WORKERS

if TYPE_CHECKING:
    import pandas as pd

    from gtspbench.publish.artifacts import Built, Inputs
    from gtspbench.publish.studies import Study
    from gtspbench.run.execution import Outcome

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Examples kept as written, and each option's default shown unless its help states it
    (a default of None or False means "not given": the help says what that does)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            not action.option_strings
            or "default" in text
            or "%(default)" in text
            or action.default in (None, False, argparse.SUPPRESS)
        ):
            return text
        return f"{text} (default: %(default)s)"


# one example per command, shown by `gtspbench COMMAND --help`
EXAMPLES = {
    "run": "gtspbench run --config bench-quick --store results/quick.sqlite",
    "status": "gtspbench status --config bench",
    "identity": "gtspbench identity show",
    "rekey": "gtspbench identity rekey --store results/mine/gtspbench.sqlite",
    "prove": "gtspbench identity prove HEAD --solvers insertion --reason 'a helper renamed'",
    "show": "gtspbench identity show",
    "report": "gtspbench report --config bench --store results/mine/gtspbench.sqlite --out my-tables",
    "claims": "gtspbench claims --store results/mine/gtspbench.sqlite --out my-tables/CLAIMS.md",
    "figures": "gtspbench figures --store results/mine/gtspbench.sqlite --out my-tables/figures",
    "rebuild": "gtspbench rebuild --check",
    "export": "gtspbench export --store results/mine/gtspbench.sqlite --out my-tables/runs.csv.gz",
    "import": "gtspbench import results/runs.csv.gz --store results/mine/gtspbench.sqlite",
    "regress": "gtspbench regress",
    "datasets": "gtspbench datasets verify",
    "solve": "gtspbench solve ../shared/gtsplib/11berlin52.gtsp --solver lkh --time-limit 1",
    "evaluate": "gtspbench evaluate --family n20-m4 --tours my-tours.jsonl --label my-model",
    "time-to-quality": "gtspbench time-to-quality --store results/mine/gtspbench.sqlite --out my-tables/ttq",
    "solvers": "gtspbench solvers",
    "configs": "gtspbench configs",
    "site": "gtspbench site --out site",
}


def _document(sub: argparse._SubParsersAction[_Parser]) -> None:
    """Give every (sub)command's --help a description (its one-line help), its example and
    the defaults of its options; nested commands (``identity rekey``) too."""
    for choice in sub._choices_actions:
        command = sub.choices[choice.dest]
        if not command.add_help:  # `train`: its own parser documents it
            continue
        command.formatter_class = _HelpFormatter
        command.description = command.description or textwrap.fill(choice.help or "", 88)
        if choice.dest in EXAMPLES:
            example = f"example:\n  {EXAMPLES[choice.dest]}"
            command.epilog = f"{command.epilog}\n\n{example}" if command.epilog else example
        for action in command._actions:
            if isinstance(action, argparse._SubParsersAction):
                _document(action)


def _version() -> str:
    """The installed distribution's version (`gtspbench --version`)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("gtspbench")
    except PackageNotFoundError:
        return "(not installed: `pip install -e .` gives it a version)"


EVALUATE_FORMATS = """file formats (JSON Lines, one object per line; gtspbench/run/external_tours.py):
  tours:  {"instance": "n20-m4-000", "tour": [1, 7, 12, 15, 20]}   optional "seed": 0
          instance: its name (a family's also its index 0-29); tour: 1-based vertex ids
          (the GTSPLIB file's node ids), one vertex per cluster, read as a cycle
  times:  {"instance": "n20-m4-000", "seconds": 0.12} for every tour, or one line
          {"batch_total_s": 3.5, "batch_size": 30}: the total, spread evenly over the tours
A malformed file is refused (one line: file, line, problem); an invalid tour is stored as a
failed run with its reason. Times are recorded as declared, not measured, and marked in tables."""


def _seconds(text: str) -> float:
    """A time limit: positive, finite, at most MAX_SECONDS (checked when the line is parsed)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not 0 < value <= MAX_SECONDS:  # NaN fails this too
        raise argparse.ArgumentTypeError(f"{text!r}: seconds must be > 0 and <= {MAX_SECONDS:g}")
    return value


def _integer(low: int, high: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text!r} must lie in {low}..{high}")
        return value

    parse.__name__ = "integer"
    return parse


def _add_budget_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--time-limit",
        type=_seconds,
        help="wall-clock seconds per solve (default: none of the three budget options: "
        "each solver's own stopping rule, or the config's budget)",
    )
    p.add_argument("--time-per-cluster", type=_seconds, help="seconds per cluster (e.g. 0.05 = 1 s per 20 clusters)")
    p.add_argument("--work-limit", type=_integer(1, MAX_COUNT), help="deterministic work limit in the solver's unit")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="gtspbench",
        description=__doc__,
        formatter_class=_HelpFormatter,
        epilog="`gtspbench COMMAND --help` describes a command, with an example;\n"
        "`gtspbench configs` lists the embedded studies.",
    )
    parser.add_argument("--version", action="version", version=f"gtspbench {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a sweep into the store (resumes: stored runs are skipped)")
    run.add_argument(
        "--config",
        help="YAML sweep file, or the name of an embedded study "
        "(`gtspbench configs` lists them); the flags below override its settings",
    )
    run.add_argument("--family", action="append", help="family name, 'all' or 'gtsplib' (repeatable; default: all)")
    run.add_argument("--instances", help="indices such as 0-9,12 (GTSPLIB: also names; default: all 30)")
    run.add_argument(
        "--solvers",
        help="comma-separated solver specs, e.g. mmfl,lkh:preset=best; "
        "label=NAME names a spec's row (command:run=./my {instance} {tour}:label=mine; "
        "default: insertion); with --config, a name or label of the config's own entries "
        "selects those entries, with their budgets and options",
    )
    run.add_argument("--seeds", help="comma-separated seeds (default 0)")
    _add_budget_args(run)
    run.add_argument(
        "--workers", type=_integer(1, MAX_WORKERS), help="processes (default 1: the timing-faithful setting)"
    )
    run.add_argument(
        "--backend",
        choices=["local", "dask"],
        default="local",
        help="local worker processes (default) or a Dask cluster",
    )
    run.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler address (default with --backend dask: a LocalCluster of --workers processes)",
    )
    run.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    run.add_argument(
        "--max-vertices", type=_integer(0, MAX_COUNT), help="GTSPLIB: at most this many vertices (default: no bound)"
    )
    run.add_argument(
        "--min-vertices", type=_integer(0, MAX_COUNT), help="GTSPLIB: at least this many vertices (default: no bound)"
    )
    run.add_argument("--symmetric-only", action="store_true", help="GTSPLIB: skip AGTSP files")
    run.add_argument("--no-progress", action="store_true", help="no progress bar (logs, CI)")
    run.add_argument(
        "--dry-run",
        action="store_true",
        help="print the plan (stored, stale, missing runs, estimated time) and run nothing",
    )

    st = sub.add_parser(
        "status",
        help="per study and solver: runs planned, current, stale and "
        "missing under the current code, with the time the missing ones need",
    )
    st.add_argument(
        "--config", action="append", help="a study (repeatable; default: every study with committed tables)"
    )
    st.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    st.add_argument("--json", action="store_true", help="one JSON document on stdout")

    ident = sub.add_parser("identity", help="run identities: re-key old runs, prove a refactor changed no tour")
    isub = ident.add_subparsers(dest="identity_command", required=True, parser_class=_Parser)
    rk = isub.add_parser(
        "rekey",
        help="give runs stored under the old (file-hash) identity the "
        "current one, computed on the source of their commit",
    )
    rk.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    pr = isub.add_parser(
        "prove",
        help="rerun the work-limited probe on REV and on the working "
        "tree; record solvers with identical tours as equivalent",
    )
    pr.add_argument("rev", help="the commit before the change, e.g. HEAD")
    pr.add_argument("--solvers", help="comma-separated solver names (default: the probe's)")
    pr.add_argument("--probe", default="regress", help="the probe's config (default regress)")
    pr.add_argument("--reason", required=True, help="what the change was (recorded)")
    pr.add_argument("--dry-run", action="store_true", help="compare, record nothing")
    isub.add_parser("show", help="each solver's version, code hash and solve-path modules")

    rep = sub.add_parser("report", help="write a study's tables (CSV, LaTeX, Markdown) from the store")
    rep.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    rep.add_argument(
        "--out",
        default=None,
        help="output directory (default: a committed study's results/tables/<study>, "
        "written only from the committed export's runs; another study's "
        "results/scratch/tables/<study>)",
    )
    rep.add_argument(
        "--config",
        help="the study: a sweep config or an embedded name (e.g. bench; "
        "`gtspbench configs` lists them); default: every stored "
        "row's current runs, into results/scratch/tables (not committed)",
    )
    rep.add_argument(
        "--gap",
        choices=["reference", "paper"],
        default="reference",
        help="gap to the best stored cost per instance, or the paper's gap to the best mean",
    )
    rep.add_argument(
        "--beside-committed",
        action="store_true",
        help="with --config: also write beside_committed.md and .csv, this store's runs beside the "
        "committed export's (both gaps, both times, both machines' calibration; `make bench-mine`)",
    )

    claims = sub.add_parser("claims", help="write results/CLAIMS.md: the paper's cells beside ours")
    claims.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    claims.add_argument(
        "--out",
        default=None,
        help="output file (default: results/CLAIMS.md, "
        "written only from the committed export's runs and the bench study)",
    )
    claims.add_argument("--config", default="bench", help="the study whose runs count (default bench)")

    figs = sub.add_parser(
        "figures", help="route maps, performance profile, gap vs n, gap distributions, gap vs time, family figures"
    )
    figs.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    figs.add_argument(
        "--out",
        default=None,
        help="output directory (default: results/figures, written only from the committed export's runs)",
    )

    reb = sub.add_parser(
        "rebuild",
        help="regenerate every committed table, figure, CLAIMS.md and README section from results/runs.csv.gz",
    )
    reb.add_argument(
        "--check", action="store_true", help="write nothing; exit 1 naming each committed file that differs"
    )
    reb.add_argument(
        "--full", action="store_true", help="with --check: rebuild everything even when no input changed (CI)"
    )
    reb.add_argument("--runs", help="the run export (default results/runs.csv.gz)")

    exp = sub.add_parser("export", help="write every stored run to a gzipped CSV (results/runs.csv.gz)")
    exp.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    exp.add_argument("--out", default=None, help="output file (default results/runs.csv.gz)")
    exp.add_argument("--force", action="store_true", help="replace an export even though it holds runs the store lacks")

    imp = sub.add_parser("import", help="add the runs of exports (runs.csv.gz) to a store")
    imp.add_argument("files", nargs="*", help="exports to import (default results/runs.csv.gz)")
    imp.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")

    reg = sub.add_parser("regress", help="rerun the deterministic CI sweep and compare with the baseline")
    reg.add_argument("--update", action="store_true", help="rewrite results/baseline/regress.csv")
    reg.add_argument("--config", help="YAML sweep (default: the embedded regress config)")

    ds = sub.add_parser("datasets", help="build, verify or list the family datasets")
    ds.add_argument("action", choices=["build", "verify", "list"])

    solve = sub.add_parser("solve", help="solve one GTSPLIB file")
    solve.add_argument("file")
    solve.add_argument("--solver", required=True, help="solver spec, e.g. lkh or lkh:preset=fast")
    solve.add_argument("--seed", type=_integer(0, MAX_COUNT), default=0)
    _add_budget_args(solve)
    solve.add_argument("--json", action="store_true", help="print one JSON object")

    ev = sub.add_parser(
        "evaluate",
        help="score tours made elsewhere: each validated and costed, stored as runs with times marked declared",
        epilog=EVALUATE_FORMATS,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ev.add_argument("--family", required=True, help="the family the tours are of (or gtsplib)")
    ev.add_argument("--tours", required=True, help="JSON Lines file of tours (format below)")
    ev.add_argument("--times", help="JSON Lines file of declared times (format below)")
    ev.add_argument("--label", required=True, help="the row name in tables, e.g. my-model")
    ev.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")

    ttq = sub.add_parser(
        "time-to-quality",
        help="gap against time from 2 ms to 10 s, the "
        "best solver at each limit, time to target, primal integral, the answer",
    )
    ttq.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    ttq.add_argument(
        "--out",
        default=None,
        help="output directory (default: results/time-to-quality, "
        "written only from the committed export's runs and the time-to-quality study)",
    )
    ttq.add_argument("--config", default="time-to-quality", help="the sweep whose runs to report")
    site = sub.add_parser("site", help="a static results site (no server, no network) from the run export")
    site.add_argument("--out", required=True, help="output folder (new, empty, or a previous site: replaced)")
    site.add_argument("--runs", help="the run export (default results/runs.csv.gz)")
    sub.add_parser("solvers", help="list the solvers and their capabilities")
    sub.add_parser("configs", help="list the embedded studies (for --config) with a line on each")
    sub.add_parser("train", help="train an MMFL model (see `gtspbench train --help`)", add_help=False)
    _document(sub)
    return parser


def _cmd_run(args: argparse.Namespace) -> int:
    from gtspbench.run.config import apply_overrides, build_config, embedded_config, load_yaml
    from gtspbench.run.runner import run_sweep
    from gtspbench.store import RETRIED_STATUS, Store

    if args.config:
        path = Path(args.config)
        data = load_yaml(path if path.exists() or path.suffix else embedded_config(args.config))
        if {"tables", "reports", "sections"} & data.keys():  # pandas: only for a config that names them
            from gtspbench.publish.reports import check_reports
            from gtspbench.publish.studies import check_tables

            check_tables(data)
            check_reports(data)
    else:
        data = {}
    budget = {
        k: getattr(args, k) for k in ("time_limit", "time_per_cluster", "work_limit") if getattr(args, k) is not None
    }
    gtsplib = {
        k: v
        for k, v in (
            ("max_vertices", args.max_vertices),
            ("min_vertices", args.min_vertices),
            ("symmetric", True if args.symmetric_only else None),
        )
        if v is not None
    }
    cfg = build_config(
        apply_overrides(
            data,
            families=args.family,
            instances=args.instances,
            budget=budget,
            gtsplib=gtsplib,
            solvers=args.solvers,
            seeds=args.seeds,
            workers=args.workers,
            store=args.store,
        )
    )
    # a remote Dask scheduler's workers run on its machines, not on this one's cores
    for line in cfg.skip_notices() + (cfg.worker_warnings() if args.scheduler is None else []):
        print(line, file=sys.stderr)
    if args.dry_run:
        from gtspbench.run.status import plan_lines, study_status

        with Store(cfg.store) as store:
            for line in plan_lines([study_status(args.config or "sweep", cfg.sweep, store)]):
                print(line)
        return 0
    with Store(cfg.store) as store:
        summary = run_sweep(
            cfg.sweep, store, cfg.workers, progress=not args.no_progress, backend=args.backend, scheduler=args.scheduler
        )
    status = ", ".join(f"{k} {v}" for k, v in sorted(summary.by_status.items())) or "nothing new"
    elsewhere = f"; {summary.stored_elsewhere} stored meanwhile by another sweep" if summary.stored_elsewhere else ""
    print(f"{summary.done} runs ({status}); {summary.skipped} already stored{elsewhere}; store {cfg.store}")
    if summary.by_status.get(RETRIED_STATUS):
        print(
            f"gtspbench: {summary.by_status[RETRIED_STATUS]} runs could not be run by the harness "
            f"(stored as {RETRIED_STATUS!r}, not as the solver's failure; rerun to retry them)",
            file=sys.stderr,
        )
        return 1
    if summary.lost:
        print(
            f"gtspbench: {len(summary.lost)} runs lost by the cluster, not stored (rerun to "
            f"retry them); first: {summary.lost[0]}",
            file=sys.stderr,
        )
        return 1
    return 0


def _existing_store(arg: str | None) -> Path:
    from gtspbench.paths import default_store

    path = Path(arg) if arg else default_store()
    if not path.exists():
        raise GtspbenchError(f"{path}: no such store; run `gtspbench run` first")
    return path


def _stored_runs(path: Path) -> pd.DataFrame:
    from gtspbench.store import Store

    with Store(path, readonly=True) as store:
        return store.runs()


def _built(study: Study, reports: list[str], inputs: Inputs) -> Built:
    """The artifacts of one study's reports, built as `gtspbench rebuild` builds them; a report
    that cannot be built here is an error that says why."""
    from gtspbench.publish.reports import build_study

    built = build_study(inputs, study, reports)
    if built.skipped:
        raise GtspbenchError(f"cannot build {built.skipped[0]}")
    return built


def _cmd_report(args: argparse.Namespace) -> int:
    from gtspbench.paths import results_dir
    from gtspbench.publish.artifacts import Inputs, write_into
    from gtspbench.publish.committed_outputs import checked_default, scratch_dir
    from gtspbench.publish.studies import Study, load_study

    if args.beside_committed and not args.config:
        raise ConfigError("--beside-committed needs --config: the study whose committed runs to compare with")
    study = load_study(args.config) if args.config else None
    store = _existing_store(args.store)
    runs = _stored_runs(store)
    if args.out:
        out = output_folder(Path(args.out))
    elif study is None:
        out = scratch_dir() / "tables"
    elif study.committed and "tables" in study.reports:
        out = checked_default(results_dir() / "tables" / study.name, store, runs)
    else:
        out = scratch_dir() / "tables" / study.name
    if study is None:
        print(
            f"gtspbench: notice: no --config: the tables hold every row of {store}; "
            "--config NAME writes one study's (`gtspbench configs` lists them)",
            file=sys.stderr,
        )
    for f in write_into(_built(study or Study.every_row(), ["tables"], Inputs(runs, gap=args.gap)), out):
        print(f)
    if args.beside_committed:
        for f in _write_beside_committed(runs, study, store, out):
            print(f)
    return 0


def _write_beside_committed(runs: pd.DataFrame, study: Study | None, store: Path, out: Path) -> list[Path]:
    from gtspbench.publish import beside_committed
    from gtspbench.publish.artifacts import write_into
    from gtspbench.publish.committed_outputs import committed_export
    from gtspbench.publish.rebuild import read_runs

    assert study is not None  # _cmd_report refused --beside-committed without --config
    committed = read_runs(input_file(committed_export()))
    return write_into(beside_committed.built(runs, committed, study, str(store)), out)


def _cmd_claims(args: argparse.Namespace) -> int:
    from gtspbench.paper.claims import nothing_to_judge
    from gtspbench.paths import results_dir
    from gtspbench.publish.artifacts import Inputs
    from gtspbench.publish.committed_outputs import checked_default, scratch_dir
    from gtspbench.publish.studies import load_study

    study = load_study(args.config)
    store = _existing_store(args.store)
    runs = _stored_runs(store)
    if args.out:
        path = output_file(Path(args.out))
    elif study.committed and "claims" in study.reports:
        path = checked_default(results_dir() / "CLAIMS.md", store, runs)
    else:
        path = scratch_dir() / f"CLAIMS-{study.name}.md"
    (claims,) = _built(study, ["claims"], Inputs(runs)).artifacts
    assert claims.runs is not None  # the claims report keeps the runs behind it
    if (reason := nothing_to_judge(runs, claims.runs)) is not None:
        raise GtspbenchError(reason)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(claims.text)
    print(path)
    return 0


def _cmd_figures(args: argparse.Namespace) -> int:
    """Every figure of the committed studies' reports (those `gtspbench figures` writes)."""
    from gtspbench.paths import results_dir
    from gtspbench.publish.artifacts import Built, Inputs, write_into
    from gtspbench.publish.committed_outputs import checked_default
    from gtspbench.publish.reports import reports_of
    from gtspbench.publish.studies import committed_studies

    store = _existing_store(args.store)
    runs = _stored_runs(store)
    out = Path(args.out) if args.out else checked_default(results_dir() / "figures", store, runs)
    built, inputs = Built(), Inputs(runs)
    for study in committed_studies():
        if names := reports_of(study, "figures"):
            built.add(_built(study, names, inputs))
    for f in write_into(built, out):
        print(f)
    return 0


def _cmd_rebuild(args: argparse.Namespace) -> int:
    from gtspbench.paper.cells import PAPER_SOURCE
    from gtspbench.paths import REPO_ROOT, results_dir
    from gtspbench.publish import manifest

    runs = input_file(Path(args.runs) if args.runs else results_dir() / "runs.csv.gz")
    problems = None
    if args.check and not args.full:
        problems = manifest.quick_check(REPO_ROOT, runs, PAPER_SOURCE)
        how = "against the manifest (no input changed since the last rebuild)"
    if problems is None:
        from gtspbench.publish import rebuild

        built = rebuild.with_manifest(rebuild.build(rebuild.read_runs(runs)), REPO_ROOT, runs)
        for why in built.skipped:
            print(f"gtspbench: notice: skipped {why}", file=sys.stderr)
        if not args.check:
            print(f"{len(rebuild.write(built))} files written")
            return 0
        problems = rebuild.differences(built)
        how = f"by rebuilding {len(built.artifacts)} artifacts"
        if rebuild.manifest_is_stale(built):
            print(
                "gtspbench: notice: results/rebuild-manifest.json predates the inputs; "
                "`gtspbench rebuild` makes the next check quick",
                file=sys.stderr,
            )
    for p in problems:
        print(p)
    print(
        f"checked {how}: {len(problems)} problems"
        + ("; run `gtspbench rebuild` and commit the result" if problems else "")
    )
    return 1 if problems else 0


def _cmd_site(args: argparse.Namespace) -> int:
    from gtspbench.paths import results_dir
    from gtspbench.publish.rebuild import read_runs
    from gtspbench.publish.site.build import build_pages, check_target, write_site

    runs, out = Path(args.runs) if args.runs else results_dir() / "runs.csv.gz", Path(args.out)
    check_target(out)  # before the minute of building
    files = write_site(build_pages(read_runs(runs), runs), out)
    print(f"{files} files written to {args.out}")
    return 0


def _cmd_time_to_quality(args: argparse.Namespace) -> int:
    from gtspbench.paths import results_dir
    from gtspbench.publish.artifacts import Inputs, write_into
    from gtspbench.publish.committed_outputs import checked_default, scratch_dir
    from gtspbench.publish.manifest import time_to_quality_dir
    from gtspbench.publish.studies import load_study

    study = load_study(args.config)
    store = _existing_store(args.store)
    runs = _stored_runs(store)
    if args.out:
        out = Path(args.out)
    elif study.committed and "time-to-quality" in study.reports:
        out = checked_default(results_dir() / Path(time_to_quality_dir(study.name)).relative_to("results"), store, runs)
    else:
        out = scratch_dir() / "time-to-quality" / study.name
    for f in write_into(_built(study, ["time-to-quality"], Inputs(runs)), out):
        print(f)
    return 0


def _cmd_regress(args: argparse.Namespace) -> int:
    import pandas as pd

    from gtspbench.publish import regress

    table = regress.regression_table(Path(args.config) if args.config else None, progress=True)
    if args.update:
        print(f"baseline written: {regress.write_baseline(table)}")
        return 0
    path = regress.baseline_path()
    if not path.exists():
        raise GtspbenchError(f"{path}: no baseline; run `gtspbench regress --update`")
    diffs = regress.compare(table, pd.read_csv(path))
    cur = table.set_index(["solver", "family"])["obj"]
    base = pd.read_csv(path).set_index(["solver", "family"])["obj"]
    better = [(k, base[k], cur[k]) for k in base.index if k in cur.index and cur[k] < base[k] * (1 - 1e-9)]
    for (solver, family), b, c in better:
        print(f"better  {solver:15s} {family:10s} Obj {c:.6f} < baseline {b:.6f}")
    for d in diffs:
        print(f"WORSE   {d.solver:15s} {d.family:10s} {d.problem}")
    print(
        f"{len(base)} cells compared, {len(diffs)} regressions, {len(better)} improvements "
        f"(tolerance {100 * regress.OBJ_RTOL:.1f}%)"
    )
    return 1 if diffs else 0


def _cmd_datasets(args: argparse.Namespace) -> int:
    from gtspbench.instances import datasets

    if args.action == "build":
        print(datasets.build())
    elif args.action == "verify":
        problems = datasets.verify()
        for p in problems:
            print(f"{p.family} {p.index}: {p.problem}")
        rows = datasets.manifest()
        print(f"{len(rows) - len(problems)} of {len(rows)} instances match their checksums")
        return 1 if problems else 0
    else:
        import pandas as pd

        df = pd.DataFrame(datasets.manifest())
        for col in ("n", "m", "size_min", "size_max"):
            df[col] = df[col].astype(int)
        df["size_mean"] = df["size_mean"].astype(float)
        summary = df.groupby("family", sort=False).agg(
            instances=("index", "count"),
            n=("n", "first"),
            m_min=("m", "min"),
            m_max=("m", "max"),
            size_mean=("size_mean", "mean"),
            size_min=("size_min", "min"),
            size_max=("size_max", "max"),
        )
        print(summary.round(2).to_string())
    return 0


def _cmd_solve(args: argparse.Namespace) -> int:
    """One solve, in the same isolated worker and under the same hard limit as a sweep's."""
    from gtspbench.instances.gtsplib import read_gtsplib
    from gtspbench.run.execution import Isolation, WorkerProcess
    from gtspbench.run.runner import BudgetSpec
    from gtspbench.run.single_solve import solve_once
    from gtspbench.run.solver_labels import parse_spec

    with _stdout_on_stderr(args.json) as write, WorkerProcess(Isolation(), "local") as worker:
        # the worker starts (about 0.2 s) while the input is read and checked
        instance = read_gtsplib(args.file)
        spec = parse_spec(args.solver)
        # an unknown solver, a bad option or seed: one line, and the worker is stopped
        bspec, outcome = solve_once(
            worker, instance, spec, args.seed, BudgetSpec(args.time_limit, args.time_per_cluster, args.work_limit)
        )
        write(_solution_line(args.json, instance.name, spec.label, bspec.label, outcome))
        # written before the worker is stopped: the user does not wait for its exit
    return 0 if outcome.solution.status.has_tour else 1


def _solution_line(as_json: bool, instance: str, solver: str, budget: str, outcome: Outcome) -> str:
    sol = outcome.solution
    if as_json:
        doc = {"instance": instance, "solver": solver, "budget": budget, **sol.to_dict(), "worker": outcome.worker}
        return json.dumps(_json_safe(doc), default=str, allow_nan=False)
    cost = "-" if sol.cost is None else f"{sol.cost:.6g}"
    return (
        f"{instance} {solver}: {sol.status.value} cost {cost} wall {sol.wall_s:.3f}s cpu {sol.cpu_s:.3f}s {sol.message}"
    ).rstrip()


def _json_safe(value: object) -> object:
    """NaN and infinities as null: JSON has no such numbers."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


@contextmanager
def _stdout_on_stderr(active: bool) -> Iterator[Callable[[str], None]]:
    """With ``--json``, whatever is printed inside (by Python, or by a library's C code at the
    file-descriptor level) goes to stderr, so stdout holds only the one JSON document.  It
    yields the function that writes a line to the real stdout."""
    if not active:
        yield lambda line: print(line, flush=True)
        return
    stdout = sys.stdout
    stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)

    def write(line: str) -> None:
        os.dup2(saved, 1)
        try:
            print(line, file=stdout, flush=True)
        finally:
            os.dup2(2, 1)

    try:
        with redirect_stdout(sys.stderr):
            yield write
    finally:
        sys.stderr.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _cmd_evaluate(args: argparse.Namespace) -> int:
    """Tours made elsewhere, scored and stored (:mod:`gtspbench.run.external_tours`)."""
    from gtspbench.paths import default_store
    from gtspbench.run.external_tours import read_submission, record_submission
    from gtspbench.store import Store

    submission = read_submission(
        args.family, Path(args.tours), args.label, Path(args.times) if args.times else None
    )  # all checked first
    path = Path(args.store) if args.store else default_store()
    with Store(path) as store:
        done = record_submission(submission, store)
    print(done.line(Path(args.tours), path))
    return 0


def _cmd_solvers(args: argparse.Namespace) -> int:
    from gtspbench import registry

    for name, why in registry.available().items():
        if why is not None:
            print(f"{name:15s} missing: {why.partition(': ')[2] or why}")
            continue
        cls = registry.solver_class(name)
        caps = cls.capabilities
        flags = [
            f"{flag}={'yes' if getattr(caps, flag) else 'no'}"
            for flag in ("asymmetric", "needs_coordinates", "needs_depot", "deterministic", "time_limited")
        ]
        print(f"{name:15s} available  v{cls.version}  " + "  ".join(flags))
    return 0


def _cmd_configs(args: argparse.Namespace) -> int:
    from gtspbench.publish.studies import load_study
    from gtspbench.run.config_catalog import catalog

    rows = catalog()
    width = max(len(name) for name, _ in rows)
    print(f"{'name':{width}s}  {'results':9s}  description   (run: gtspbench run --config NAME)")
    for name, line in rows:
        committed = load_study(name).committed
        print(f"{name:{width}s}  {'committed' if committed else '-':9s}  {line}")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from gtspbench.paths import results_dir
    from gtspbench.publish.export import write_export
    from gtspbench.store import Store

    out = Path(args.out) if args.out else results_dir() / "runs.csv.gz"
    with Store(_existing_store(args.store), readonly=True) as store:
        runs = store.runs()
    write_export(runs, out, force=args.force)
    print(f"{len(runs)} runs -> {out}")
    return 0


def _cmd_import(args: argparse.Namespace) -> int:
    from gtspbench.paths import default_store, results_dir
    from gtspbench.publish.export import read_export
    from gtspbench.store import Store

    files = [Path(f) for f in args.files] or [results_dir() / "runs.csv.gz"]
    with Store(Path(args.store) if args.store else default_store()) as store:
        for path in files:
            runs = read_export(path)  # every row checked first: nothing of a bad file is stored
            print(f"{path}: {store.import_runs(runs)} of {len(runs)} runs new")
    return 0


def _cmd_status(args: argparse.Namespace) -> int:
    from gtspbench.run.config import build_config, embedded_config, load_yaml
    from gtspbench.run.status import committed_status, plan_lines, study_status
    from gtspbench.store import Store

    with Store(_existing_store(args.store), readonly=True) as store:
        if args.config:
            rows = []
            for name in args.config:
                path = Path(name)
                cfg = build_config(load_yaml(path if path.exists() or path.suffix else embedded_config(name)))
                rows.append(study_status(name, cfg.sweep, store))
        else:
            rows = committed_status(store)
    if args.json:
        print(json.dumps([r.to_dict() for r in rows], indent=1))
    else:
        for line in plan_lines(rows):
            print(line)
    return 0


def _cmd_identity(args: argparse.Namespace) -> int:
    if args.identity_command == "show":
        from gtspbench.fingerprint import SourceTree, solve_path

        for name in registry.names():
            try:
                cls = registry.solver_class(name)
            except GtspbenchError as exc:
                print(f"{name}: not available ({exc})")
                continue
            modules = solve_path(SourceTree.current(cls.__module__), cls.__module__)
            print(
                f"{name} version {cls.version} code {cls.code_fingerprint()}: "
                f"{len(modules)} modules: {', '.join(modules)}"
            )
        return 0
    if args.identity_command == "rekey":
        from gtspbench.identity.rekey import rekey_store
        from gtspbench.paths import default_store
        from gtspbench.store import Store

        with Store(Path(args.store) if args.store else default_store()) as store:
            report = rekey_store(store, progress=lambda m: print(m, file=sys.stderr))
        kept = "; ".join(f"{n} {why}" for why, n in sorted(report.kept.items()))
        print(f"{report.rekeyed} runs re-keyed; kept their old key (stale): {kept or 'none'}")
        return 0
    from gtspbench.run import equivalence

    solvers = [s.strip() for s in args.solvers.split(",")] if args.solvers else None
    verdicts = equivalence.prove(args.rev, solvers, args.probe, progress=lambda m: print(m, file=sys.stderr))
    for v in verdicts:
        print(
            f"{v.solver}: {v.from_code} -> {v.to_code}: {v.runs} solves, "
            + ("identical tours" if v.equal else f"DIFFERENT: {v.difference}")
        )
    if not args.dry_run:
        print(f"{equivalence.record(verdicts, args.rev, args.reason)} equivalences recorded")
    return 0 if all(v.equal for v in verdicts) else 1


COMMANDS = {
    "run": _cmd_run,
    "status": _cmd_status,
    "identity": _cmd_identity,
    "export": _cmd_export,
    "import": _cmd_import,
    "report": _cmd_report,
    "claims": _cmd_claims,
    "figures": _cmd_figures,
    "rebuild": _cmd_rebuild,
    "time-to-quality": _cmd_time_to_quality,
    "regress": _cmd_regress,
    "datasets": _cmd_datasets,
    "solve": _cmd_solve,
    "solvers": _cmd_solvers,
    "configs": _cmd_configs,
    "evaluate": _cmd_evaluate,
    "site": _cmd_site,
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] and argv[0] in registry.command_names():  # a solver package's own command
        try:
            command = registry.command(argv[0])
        except GtspbenchError as exc:
            print(f"gtspbench: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        return command(argv[1:])  # it owns its arguments (`gtspbench train --help`)
    args = build_parser().parse_args(argv)
    try:
        with stopping.handled():  # SIGTERM unwinds like Ctrl-C: workers go, status 143
            return COMMANDS[args.command](args)
    except GtspbenchError as exc:
        print(f"gtspbench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. `gtspbench solvers | head -1`
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        print("gtspbench: error: standard output was closed (broken pipe)", file=sys.stderr)
        return EXIT_USAGE
    except sqlite3.Error as exc:  # a store damaged while it was being read
        print(f"gtspbench: error: the store: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except stopping.Stopped as exc:
        how = "terminated" if exc.signum == signal.SIGTERM else "interrupted"
        print(f"gtspbench: {how} ({exc}); stored runs are kept, rerun to resume", file=sys.stderr)
        return exc.exit_status  # 130 for SIGINT, 143 for SIGTERM
    except KeyboardInterrupt:
        print("gtspbench: interrupted; stored runs are kept, rerun to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
