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
import threading
from contextlib import contextmanager, redirect_stdout
from pathlib import Path

from gtspbench import registry
from gtspbench.errors import GtspbenchError

EXIT_USAGE = 2


class _Terminated(KeyboardInterrupt):
    """SIGTERM: unwound like Ctrl-C, so the sweep stops its workers and their children."""


def _terminate(signum, frame):
    raise _Terminated()


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


MAX_SECONDS = 1e6  # = gtspbench.runner.MAX_SECONDS (not imported: the parser loads fast)
MAX_COUNT = 2**63 - 1  # SQLite's INTEGER range
MAX_WORKERS = 1024


def _seconds(text: str) -> float:
    """A time limit: positive, finite, at most MAX_SECONDS (checked when the line is parsed)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not 0 < value <= MAX_SECONDS:  # NaN fails this too
        raise argparse.ArgumentTypeError(f"{text!r}: seconds must be > 0 and <= {MAX_SECONDS:g}")
    return value


def _integer(low: int, high: int):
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
    p.add_argument("--time-limit", type=_seconds, help="wall-clock seconds per solve")
    p.add_argument("--time-per-cluster", type=_seconds, help="seconds per cluster (e.g. 0.05 = 1 s per 20 clusters)")
    p.add_argument("--work-limit", type=_integer(1, MAX_COUNT),
                   help="deterministic work limit in the solver's unit")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="gtspbench", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a sweep into the store (resumes: stored runs are skipped)")
    run.add_argument("--config", help="YAML sweep file, or the name of an embedded one (bench, bench-quick)")
    run.add_argument("--family", action="append", help="family name, 'all' or 'gtsplib' (repeatable)")
    run.add_argument("--instances", help="indices such as 0-9,12 (GTSPLIB: also names)")
    run.add_argument("--solvers", help="comma-separated solver specs, e.g. mmfl,lkh:preset=best")
    run.add_argument("--seeds", help="comma-separated seeds (default 0)")
    _add_budget_args(run)
    run.add_argument("--workers", type=_integer(1, MAX_WORKERS),
                     help="processes (default 1: the timing-faithful setting)")
    run.add_argument("--backend", choices=["local", "dask"], default="local",
                     help="local worker processes (default) or a Dask cluster")
    run.add_argument("--scheduler", metavar="ADDRESS",
                     help="Dask scheduler address (default with --backend dask: a LocalCluster of --workers processes)")
    run.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    run.add_argument("--max-vertices", type=_integer(0, MAX_COUNT), help="GTSPLIB: at most this many vertices")
    run.add_argument("--min-vertices", type=_integer(0, MAX_COUNT), help="GTSPLIB: at least this many vertices")
    run.add_argument("--symmetric-only", action="store_true", help="GTSPLIB: skip AGTSP files")
    run.add_argument("--no-progress", action="store_true")
    run.add_argument("--dry-run", action="store_true",
                     help="print the plan (stored, stale, missing runs, estimated time) and run nothing")

    st = sub.add_parser("status", help="per study and solver: runs planned, current, stale and "
                        "missing under the current code, with the time the missing ones need")
    st.add_argument("--config", action="append",
                    help="a study (repeatable; default: every study with committed tables)")
    st.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    st.add_argument("--json", action="store_true", help="one JSON document on stdout")

    ident = sub.add_parser("identity", help="run identities: re-key old runs, prove a refactor "
                           "changed no tour")
    isub = ident.add_subparsers(dest="identity_command", required=True, parser_class=_Parser)
    rk = isub.add_parser("rekey", help="give runs stored under the old (file-hash) identity the "
                         "current one, computed on the source of their commit")
    rk.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    pr = isub.add_parser("prove", help="rerun the work-limited probe on REV and on the working "
                         "tree; record solvers with identical tours as equivalent")
    pr.add_argument("rev", help="the commit before the change, e.g. HEAD")
    pr.add_argument("--solvers", help="comma-separated solver names (default: the probe's)")
    pr.add_argument("--probe", default="regress", help="the probe's config (default regress)")
    pr.add_argument("--reason", required=True, help="what the change was (recorded)")
    pr.add_argument("--dry-run", action="store_true", help="compare, record nothing")
    isub.add_parser("show", help="each solver's version, code hash and solve-path modules")

    rep = sub.add_parser("report", help="write a study's tables (CSV, LaTeX, Markdown) from the store")
    rep.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    rep.add_argument("--out", default=None, help="output directory (default results/tables/<study>)")
    rep.add_argument("--config", help="the study: a sweep config or an embedded name (e.g. bench); "
                                      "default: every stored row's current runs, into "
                                      "results/scratch/tables (not committed)")
    rep.add_argument("--gap", choices=["reference", "paper"], default="reference",
                     help="gap to the best stored cost per instance, or the paper's gap to the best mean")

    claims = sub.add_parser("claims", help="write results/CLAIMS.md: the paper's cells beside ours")
    claims.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    claims.add_argument("--out", default=None, help="output file (default results/CLAIMS.md)")
    claims.add_argument("--config", default="bench", help="the study whose runs count (default bench)")

    figs = sub.add_parser("figures", help="route maps, performance profile, gap vs time, family figures")
    figs.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    figs.add_argument("--out", default=None, help="output directory (default results/figures)")

    reb = sub.add_parser("rebuild", help="regenerate every committed table, figure, CLAIMS.md and "
                                         "README section from results/runs.csv.gz")
    reb.add_argument("--check", action="store_true",
                     help="write nothing; exit 1 naming each committed file that differs")
    reb.add_argument("--full", action="store_true",
                     help="with --check: rebuild everything even when no input changed (CI)")
    reb.add_argument("--runs", help="the run export (default results/runs.csv.gz)")

    exp = sub.add_parser("export", help="write every stored run to a gzipped CSV (results/runs.csv.gz)")
    exp.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    exp.add_argument("--out", default=None, help="output file (default results/runs.csv.gz)")
    exp.add_argument("--force", action="store_true",
                     help="replace an export even though it holds runs the store lacks")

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

    ttq = sub.add_parser("time-to-quality", help="gap against time from 2 ms to 10 s, the "
                         "best solver at each limit, time to target, primal integral, the answer")
    ttq.add_argument("--store", help="SQLite store (default results/gtspbench.sqlite)")
    ttq.add_argument("--out", default=None, help="output directory (default results/time-to-quality)")
    ttq.add_argument("--config", default="time-to-quality", help="the sweep whose runs to report")
    sub.add_parser("solvers", help="list the solvers and their capabilities")
    sub.add_parser("train", help="train an MMFL model (see `gtspbench train --help`)", add_help=False)
    return parser


def _cmd_run(args) -> int:
    from gtspbench.config import build_config, embedded_config, load_yaml
    from gtspbench.runner import run_sweep
    from gtspbench.store import Store

    if args.config:
        path = Path(args.config)
        data = load_yaml(path if path.exists() or path.suffix else embedded_config(args.config))
    else:
        data = {}
    if args.family:
        data["families"] = args.family
    for key in ("instances", "solvers", "seeds", "workers", "store"):
        if getattr(args, key) is not None:
            data[key] = getattr(args, key)
    budget = {k: getattr(args, k) for k in ("time_limit", "time_per_cluster", "work_limit")
              if getattr(args, k) is not None}
    if budget:
        data["budget"] = budget
    gfilter = dict(data.get("gtsplib") or {})
    if args.max_vertices is not None:
        gfilter["max_vertices"] = args.max_vertices
    if args.min_vertices is not None:
        gfilter["min_vertices"] = args.min_vertices
    if args.symmetric_only:
        gfilter["symmetric"] = True
    if args.instances is not None and "gtsplib" in (args.family or []):
        gfilter["instances"] = args.instances  # GTSPLIB's selection is its own key
    if gfilter:
        data["gtsplib"] = gfilter
    cfg = build_config(data)
    for line in cfg.skip_notices():
        print(line, file=sys.stderr)
    if args.dry_run:
        from gtspbench.status import plan_lines, study_status

        with Store(cfg.store) as store:
            for line in plan_lines([study_status(args.config or "sweep", cfg.sweep,
                                                 store)]):
                print(line)
        return 0
    with Store(cfg.store) as store:
        summary = run_sweep(cfg.sweep, store, cfg.workers, progress=not args.no_progress,
                            backend=args.backend, scheduler=args.scheduler)
    status = ", ".join(f"{k} {v}" for k, v in sorted(summary.by_status.items())) or "nothing new"
    elsewhere = (f"; {summary.stored_elsewhere} stored meanwhile by another sweep"
                 if summary.stored_elsewhere else "")
    print(f"{summary.done} runs ({status}); {summary.skipped} already stored{elsewhere}; "
          f"store {cfg.store}")
    if summary.by_status.get("harness"):
        print(f"gtspbench: {summary.by_status['harness']} runs could not be run by the harness "
              "(stored as 'harness', not as the solver's failure; rerun to retry them)",
              file=sys.stderr)
        return 1
    if summary.lost:
        print(f"gtspbench: {len(summary.lost)} runs lost by the cluster, not stored (rerun to "
              f"retry them); first: {summary.lost[0]}", file=sys.stderr)
        return 1
    return 0


def _existing_store(arg: str | None) -> Path:
    from gtspbench.paths import default_store

    path = Path(arg) if arg else default_store()
    if not path.exists():
        raise GtspbenchError(f"{path}: no such store; run `gtspbench run` first")
    return path


def _stored_runs(args):
    from gtspbench.store import Store

    with Store(_existing_store(args.store), readonly=True) as store:
        return store.runs()


def _cmd_report(args) -> int:
    from gtspbench.paths import results_dir
    from gtspbench.studies import load_study, write_report

    study = load_study(args.config) if args.config else None
    out = Path(args.out) if args.out else (results_dir() / "tables" / study.name if study
                                           else results_dir() / "scratch" / "tables")
    for f in write_report(_stored_runs(args), out, study, args.gap):
        print(f)
    return 0


def _cmd_claims(args) -> int:
    from gtspbench.claims import claims_text
    from gtspbench.paths import results_dir
    from gtspbench.studies import load_study, study_runs

    runs = _stored_runs(args)
    chosen, _ = study_runs(runs, load_study(args.config))
    path = Path(args.out) if args.out else results_dir() / "CLAIMS.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(claims_text(runs, chosen))
    print(path)
    return 0


def _cmd_figures(args) -> int:
    from gtspbench import figures
    from gtspbench.paths import results_dir
    from gtspbench.studies import load_study, study_runs

    out = Path(args.out) if args.out else results_dir() / "figures"
    runs = _stored_runs(args)
    bench, _ = study_runs(runs, load_study("bench"))
    anytime, _ = study_runs(runs, load_study("anytime"))
    figs = (figures.family_figures() + figures.route_maps(bench) + figures.performance_profile(bench)
            + figures.gap_vs_time(anytime))
    out.mkdir(parents=True, exist_ok=True)
    for fig in figs:
        (out / f"{fig.name}.json").write_text(fig.sidecar())
        print(fig.draw(out / f"{fig.name}.png"))
    return 0


def _cmd_rebuild(args) -> int:
    from gtspbench import manifest
    from gtspbench.paper import PAPER_SOURCE
    from gtspbench.paths import REPO_ROOT, results_dir

    runs = Path(args.runs) if args.runs else results_dir() / "runs.csv.gz"
    problems = None
    if args.check and not args.full:
        problems = manifest.quick_check(REPO_ROOT, runs, PAPER_SOURCE)
        how = "against the manifest (no input changed since the last rebuild)"
    if problems is None:
        from gtspbench import rebuild

        built = rebuild.with_manifest(rebuild.build(rebuild.read_runs(runs)), REPO_ROOT, runs)
        for why in built.skipped:
            print(f"gtspbench: notice: skipped {why}", file=sys.stderr)
        if not args.check:
            print(f"{len(rebuild.write(built))} files written")
            return 0
        problems = rebuild.differences(built)
        how = f"by rebuilding {len(built.artifacts)} artifacts"
        if rebuild.manifest_is_stale(built):
            print("gtspbench: notice: results/rebuild-manifest.json predates the inputs; "
                  "`gtspbench rebuild` makes the next check quick", file=sys.stderr)
    for p in problems:
        print(p)
    print(f"checked {how}: {len(problems)} problems"
          + ("; run `gtspbench rebuild` and commit the result" if problems else ""))
    return 1 if problems else 0


def _cmd_time_to_quality(args) -> int:
    from gtspbench.config import build_config, embedded_config, load_yaml
    from gtspbench.paths import results_dir
    from gtspbench.store import Store
    from gtspbench.time_to_quality import write_report

    path = Path(args.config)
    sweep = build_config(load_yaml(path if path.exists() or path.suffix
                                   else embedded_config(args.config))).sweep
    out = Path(args.out) if args.out else results_dir() / "time-to-quality"
    with Store(_existing_store(args.store)) as store:
        runs = store.runs()
    for f in write_report(runs, sweep, out):
        print(f)
    return 0


def _cmd_regress(args) -> int:
    import pandas as pd

    from gtspbench import regress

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
    print(f"{len(base)} cells compared, {len(diffs)} regressions, {len(better)} improvements "
          f"(tolerance {100 * regress.OBJ_RTOL:.1f}%)")
    return 1 if diffs else 0


def _cmd_datasets(args) -> int:
    from gtspbench import datasets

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
            instances=("index", "count"), n=("n", "first"), m_min=("m", "min"), m_max=("m", "max"),
            size_mean=("size_mean", "mean"), size_min=("size_min", "min"), size_max=("size_max", "max"))
        print(summary.round(2).to_string())
    return 0


def _cmd_solve(args) -> int:
    """One solve, in the same isolated worker and under the same hard limit as a sweep's."""
    from gtspbench.execution import Isolation, Task, WorkerProcess
    from gtspbench.gtsplib import read_gtsplib
    from gtspbench.runner import BudgetSpec, SolverSpec, Sweep
    from gtspbench.scratch import remove_orphaned_scratch

    with _stdout_on_stderr(args.json) as write, WorkerProcess(Isolation(), "local") as worker:
        # the worker starts (about 0.2 s) while the input is read and checked
        instance = read_gtsplib(args.file)
        spec = SolverSpec.parse(args.solver)
        spec.build()  # unknown solver, bad option: one line, and the worker is stopped
        sweep = Sweep([instance], [spec], [args.seed], [BudgetSpec(
            args.time_limit, args.time_per_cluster, args.work_limit)])
        spec, instance, seed, bspec = next(sweep.tasks())
        remove_orphaned_scratch()  # left by a sweep that was killed (SIGKILL) with its workers
        outcome = worker.run(Task(0, spec.solver_class(), spec.options, instance, seed,
                                  bspec.resolve(instance)))
        write(_solution_line(args.json, instance.name, spec.label, bspec.label, outcome))
        # written before the worker is stopped: the user does not wait for its exit
    return 0 if outcome.solution.status.has_tour else 1


def _solution_line(as_json: bool, instance: str, solver: str, budget: str, outcome) -> str:
    sol = outcome.solution
    if as_json:
        doc = {"instance": instance, "solver": solver, "budget": budget,
               **sol.to_dict(), "worker": outcome.worker}
        return json.dumps(_json_safe(doc), default=str, allow_nan=False)
    cost = "-" if sol.cost is None else f"{sol.cost:.6g}"
    return (f"{instance} {solver}: {sol.status.value} cost {cost} "
            f"wall {sol.wall_s:.3f}s cpu {sol.cpu_s:.3f}s {sol.message}").rstrip()


def _json_safe(value):
    """NaN and infinities as null: JSON has no such numbers."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


@contextmanager
def _stdout_on_stderr(active: bool):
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


def _cmd_solvers(args) -> int:
    from gtspbench import registry

    for name, why in registry.available().items():
        if why is not None:
            print(f"{name:15s} missing: {why.partition(': ')[2] or why}")
            continue
        cls = registry.solver_class(name)
        caps = cls.capabilities
        flags = [f"{flag}={'yes' if getattr(caps, flag) else 'no'}"
                 for flag in ("asymmetric", "needs_coordinates", "needs_depot", "deterministic",
                              "time_limited")]
        print(f"{name:15s} available  v{cls.version}  " + "  ".join(flags))
    return 0


def _cmd_export(args) -> int:
    from gtspbench.export import write_export
    from gtspbench.paths import results_dir
    from gtspbench.store import Store

    out = Path(args.out) if args.out else results_dir() / "runs.csv.gz"
    with Store(_existing_store(args.store), readonly=True) as store:
        runs = store.runs()
    write_export(runs, out, force=args.force)
    print(f"{len(runs)} runs -> {out}")
    return 0


def _cmd_import(args) -> int:
    from gtspbench.export import read_export
    from gtspbench.paths import default_store, results_dir
    from gtspbench.store import Store

    files = [Path(f) for f in args.files] or [results_dir() / "runs.csv.gz"]
    with Store(Path(args.store) if args.store else default_store()) as store:
        for path in files:
            runs = read_export(path)  # every row checked first: nothing of a bad file is stored
            print(f"{path}: {store.import_runs(runs)} of {len(runs)} runs new")
    return 0


def _cmd_status(args) -> int:
    from gtspbench.config import build_config, embedded_config, load_yaml
    from gtspbench.status import committed_status, plan_lines, study_status
    from gtspbench.store import Store

    with Store(_existing_store(args.store), readonly=True) as store:
        if args.config:
            rows = []
            for name in args.config:
                path = Path(name)
                cfg = build_config(load_yaml(path if path.exists() or path.suffix
                                             else embedded_config(name)))
                rows.append(study_status(name, cfg.sweep, store))
        else:
            rows = committed_status(store)
    if args.json:
        print(json.dumps([r.to_dict() for r in rows], indent=1))
    else:
        for line in plan_lines(rows):
            print(line)
    return 0


def _cmd_identity(args) -> int:
    if args.identity_command == "show":
        from gtspbench.fingerprint import SourceTree, solve_path

        for name in registry.names():
            try:
                cls = registry.solver_class(name)
            except GtspbenchError as exc:
                print(f"{name}: not available ({exc})")
                continue
            modules = solve_path(SourceTree.current(cls.__module__), cls.__module__)
            print(f"{name} version {cls.version} code {cls.code_fingerprint()}: "
                  f"{len(modules)} modules: {', '.join(modules)}")
        return 0
    if args.identity_command == "rekey":
        from gtspbench.paths import default_store
        from gtspbench.rekey import rekey_store
        from gtspbench.store import Store

        with Store(Path(args.store) if args.store else default_store()) as store:
            report = rekey_store(store, progress=lambda m: print(m, file=sys.stderr))
        kept = "; ".join(f"{n} {why}" for why, n in sorted(report.kept.items()))
        print(f"{report.rekeyed} runs re-keyed; kept their old key (stale): {kept or 'none'}")
        return 0
    from gtspbench import equivalence

    solvers = [s.strip() for s in args.solvers.split(",")] if args.solvers else None
    verdicts = equivalence.prove(args.rev, solvers, args.probe,
                                 progress=lambda m: print(m, file=sys.stderr))
    for v in verdicts:
        print(f"{v.solver}: {v.from_code} -> {v.to_code}: {v.runs} solves, "
              + ("identical tours" if v.equal else f"DIFFERENT: {v.difference}"))
    if not args.dry_run:
        print(f"{equivalence.record(verdicts, args.rev, args.reason)} equivalences recorded")
    return 0 if all(v.equal for v in verdicts) else 1


COMMANDS = {"run": _cmd_run, "status": _cmd_status, "identity": _cmd_identity, "export": _cmd_export,
            "import": _cmd_import, "report": _cmd_report, "claims": _cmd_claims,
            "figures": _cmd_figures, "rebuild": _cmd_rebuild, "time-to-quality": _cmd_time_to_quality,
            "regress": _cmd_regress, "datasets": _cmd_datasets,
            "solve": _cmd_solve, "solvers": _cmd_solvers}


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
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main else None  # unwind: workers go
    try:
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
    except _Terminated:
        print("gtspbench: terminated; stored runs are kept, rerun to resume", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("gtspbench: interrupted; stored runs are kept, rerun to resume", file=sys.stderr)
        return 130
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
