"""Issue 31's store, export, output-path and stopping probes, run by hostile_probes.py.

* foreign store: a store with a trigger, a view, a newer schema, an unknown column or an
  index of its own, given to ``run`` -- one line, exit 2, before any solving;
* bad export: ``import`` of an export without ``created_at``, with a seed of 2**70 or cut
  short, and ``rebuild --check --runs`` of a missing, truncated, empty, non-gzip or id-less
  file -- one line, exit 2 (``--check`` writes nothing);
* bad output path: ``export``, ``report`` and ``claims --out`` into a read-only folder, under
  a file, or a file where a folder is meant (or the reverse) -- one line, exit 2;
* judged otherwise: an instance named ``NA`` exported and imported again (exit 0, every run
  new), and SIGTERM / SIGINT in a sweep's warm-up and solve (exit 143 / 130 within 20 s, one
  line, no worker left).
"""

from __future__ import annotations

import csv
import gzip
import io
import os
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TESTS = REPO / "tests"
GTSP = TESTS / "data" / "gtsplib"
STOP_S = 20  # the most a stopped sweep may take to exit


def _cli(argv: list[str], env: dict | None = None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gtspbench.cli", *argv],
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
        timeout=300,
        cwd=tempfile.gettempdir(),
        **kw,
    )


def _foreign_stores(tmp: Path) -> dict[str, Path]:
    made = {
        "trigger": "CREATE TRIGGER t AFTER INSERT ON runs BEGIN UPDATE runs SET cost = 0 WHERE id = NEW.id; END",
        "view": "CREATE VIEW v AS SELECT * FROM runs",
        "newer schema": "PRAGMA user_version = 99",
        "unknown column": "ALTER TABLE runs ADD COLUMN energy REAL NOT NULL DEFAULT 0",
        "own unique index": "CREATE UNIQUE INDEX one ON runs (solver)",
    }
    stores = {}
    for name, sql in made.items():
        path = tmp / f"foreign-{name.replace(' ', '-')}.sqlite"
        _cli(
            [
                "run",
                "--family",
                "n20-m4",
                "--instances",
                "0",
                "--solvers",
                "insertion",
                "--store",
                str(path),
                "--no-progress",
            ]
        )
        conn = sqlite3.connect(path)
        conn.execute(sql)
        conn.commit()
        conn.close()
        stores[name] = path
    return stores


def _good_export(tmp: Path) -> Path:
    store, out = tmp / "exported.sqlite", tmp / "good.csv.gz"
    _cli(
        [
            "run",
            "--family",
            "n20-m4",
            "--instances",
            "0-1",
            "--solvers",
            "insertion",
            "--store",
            str(store),
            "--no-progress",
        ]
    )
    _cli(["export", "--store", str(store), "--out", str(out)])
    return out


def _rewritten(export: Path, path: Path, change) -> Path:
    """``export`` with ``change(header, rows)`` applied to its rows, gzipped again."""
    rows = list(csv.reader(io.StringIO(gzip.decompress(export.read_bytes()).decode())))
    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerows(change(rows[0], rows))
    path.write_bytes(gzip.compress(text.getvalue().encode()))
    return path


def _drop(column: str):
    def change(header: list[str], rows: list[list[str]]) -> list[list[str]]:
        at = header.index(column)
        return [row[:at] + row[at + 1 :] for row in rows]

    return change


def _seed_of_2_70(header: list[str], rows: list[list[str]]) -> list[list[str]]:
    at = header.index("seed")
    return [rows[0]] + [row[:at] + [str(2**70)] + row[at + 1 :] for row in rows[1:]]


def probes(tmp: Path) -> list[tuple[str, str, list[str], dict]]:
    """(class, probe, argv, environment) of the one-line, exit-2 probes."""
    out = []
    run = ["run", "--family", "n20-m4", "--instances", "0", "--solvers", "insertion", "--no-progress"]
    for name, store in _foreign_stores(tmp).items():
        out.append(("foreign store", f"run: {name}", run + ["--store", str(store)], {}))
    export = _good_export(tmp)
    bad = {
        "no created_at": _rewritten(export, tmp / "no-created.csv.gz", _drop("created_at")),
        "seed 2**70": _rewritten(export, tmp / "seed.csv.gz", _seed_of_2_70),
    }
    truncated = tmp / "truncated.csv.gz"
    truncated.write_bytes(export.read_bytes()[:300])
    bad["truncated gzip"] = truncated
    for name, path in bad.items():
        out.append(
            ("bad export", f"import: {name}", ["import", str(path), "--store", str(tmp / "imported.sqlite")], {})
        )
    (tmp / "empty.csv.gz").write_bytes(b"")
    (tmp / "plain.csv.gz").write_text("not, an export\n")
    runs_files = {
        "missing": tmp / "missing.csv.gz",
        "truncated": truncated,
        "empty": tmp / "empty.csv.gz",
        "not gzip": tmp / "plain.csv.gz",
        "no id": _rewritten(export, tmp / "no-id.csv.gz", _drop("id")),
    }
    for name, path in runs_files.items():
        out.append(("bad export", f"rebuild --runs: {name}", ["rebuild", "--check", "--full", "--runs", str(path)], {}))
    store = ["--store", str(tmp / "exported.sqlite")]
    (tmp / "a-file").write_text("x")
    read_only = "/sys" if os.geteuid() == 0 else str(_read_only_folder(tmp))
    for command, target in (("export", "file"), ("report", "folder"), ("claims", "file")):
        wrong = str(tmp / "a-file") if target == "folder" else str(tmp)
        for name, path in (
            ("read-only folder", f"{read_only}/out"),
            ("under a file", str(tmp / "a-file" / "out")),
            (f"not a {target}", wrong),
        ):
            out.append(("bad output path", f"{command} --out: {name}", [command, *store, "--out", path], {}))
    return out


def _read_only_folder(tmp: Path) -> Path:
    folder = tmp / "read-only"
    folder.mkdir(exist_ok=True)
    folder.chmod(0o555)
    return folder


def _na_round_trip(tmp: Path) -> tuple[bool, str]:
    lib = tmp / "lib-na"
    lib.mkdir()
    text = (GTSP / "3burma14.gtsp").read_text()
    (lib / "3burma14.gtsp").write_text(text)
    (lib / "NA.gtsp").write_text(text.replace("NAME : 3burma14", "NAME : NA"))
    env = {"GTSPBENCH_GTSPLIB": str(lib)}
    store, export = tmp / "na.sqlite", tmp / "na.csv.gz"
    _cli(["run", "--family", "gtsplib", "--solvers", "insertion", "--store", str(store), "--no-progress"], env)
    _cli(["export", "--store", str(store), "--out", str(export)], env)
    res = _cli(["import", str(export), "--store", str(tmp / "na-again.sqlite")], env)
    return (
        res.returncode == 0 and ": 2 of 2 runs new" in res.stdout,
        f"exit {res.returncode}: {(res.stdout + res.stderr).strip()[-150:]}",
    )


def _stopped(tmp: Path, phase: str, sig: signal.Signals) -> tuple[bool, str]:
    """A sweep sent ``sig`` in ``phase`` (known from stop_solvers' phase files)."""
    marks = tmp / f"marks-{phase}-{sig.name}"
    marks.mkdir()
    option = "slow_warm_up=1" if phase == "warm-up" else "slow_from=0"
    env = {
        **os.environ,
        "GTSPBENCH_STOP_DIR": str(marks),
        "PYTHONPATH": os.pathsep.join([os.environ.get("PYTHONPATH", ""), str(TESTS)]),
    }
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gtspbench.cli",
            "run",
            "--family",
            "n20-m4",
            "--instances",
            "0-3",
            "--solvers",
            f"stop_solvers:Phased:{option}",
            "--store",
            str(marks / "s.sqlite"),
            "--no-progress",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tempfile.gettempdir(),
    )
    mark = marks / ("warm-up" if phase == "warm-up" else "solve-n20-m4-000")
    deadline = time.monotonic() + 120
    while not mark.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    if not mark.exists():
        proc.kill()
        return False, f"never reached {phase}: {proc.communicate()[1].strip()[-150:]}"
    proc.send_signal(sig)
    sent = time.monotonic()
    try:
        _, err = proc.communicate(timeout=STOP_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return False, f"still running {STOP_S} s after {sig.name}"
    took, lines = time.monotonic() - sent, err.strip().splitlines()
    ok = proc.returncode == 128 + sig and len(lines) == 1 and "Traceback" not in err
    return ok, f"exit {proc.returncode} after {took:.2f} s: {lines[-1][:100] if lines else ''}"


def judged_probes(tmp: Path) -> list[tuple[str, str, bool, str]]:
    """(class, probe, ok, detail) of the probes judged otherwise than by one line, exit 2."""
    out = [("NA instance re-imported", "export then import", *_na_round_trip(tmp))]
    for phase in ("warm-up", "solving"):
        for sig in (signal.SIGTERM, signal.SIGINT):
            out.append(("sweep stopped by a signal", f"{sig.name} in {phase}", *_stopped(tmp, phase, sig)))
    return out
