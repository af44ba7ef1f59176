"""Durability and provenance of the store: WAL, one commit per run, a sweep killed with
SIGKILL at random moments and resumed stores each run exactly once, rows say what ran them."""

import json
import os
import random
import select
import sqlite3
import subprocess
import sys
import time
import uuid
from dataclasses import fields
from pathlib import Path

import pytest
from fault_solvers import DURABILITY_RUNS
from helpers import TESTS_DIR, marked_processes, needs

from gtspbench.instances.collections import load_collection
from gtspbench.publish.reports import write_report
from gtspbench.run.runner import SolverSpec, Sweep, run_sweep
from gtspbench.store import KEY_COLUMNS, ROW_COLUMNS, SCHEMA, SCHEMA_VERSION, RunRecord, Store

TESTS = TESTS_DIR
SWEEP = (
    f"import sys; sys.path.insert(0, {str(TESTS)!r}); "
    "from fault_solvers import durability_sweep; durability_sweep(sys.argv[1])"
)
KILLS = 20


def _start(store: Path, env: dict) -> subprocess.Popen:
    proc = subprocess.Popen(
        [sys.executable, "-c", SWEEP, str(store)], stdout=subprocess.PIPE, cwd=TESTS.parent, env=env
    )
    ready, _, _ = select.select([proc.stdout], [], [], 120)
    assert ready and proc.stdout.readline() == b"ready\n"
    return proc


def _checked_rows(store: Path) -> int:
    """Open the store as a resuming sweep would; it must be intact, without duplicates."""
    conn = sqlite3.connect(store)
    try:
        assert conn.execute("PRAGMA integrity_check").fetchone() == ("ok",)
        keys = ", ".join(KEY_COLUMNS)
        dup = conn.execute(f"SELECT {keys}, COUNT(*) FROM runs GROUP BY {keys} HAVING COUNT(*) > 1")
        assert dup.fetchall() == []
        return conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    finally:
        conn.close()


def _rows(store: Path) -> int:
    try:
        conn = sqlite3.connect(f"file:{store}?mode=ro", uri=True)
        try:
            return conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:  # not created yet
        return 0


def _kill_at_a_random_moment(proc: subprocess.Popen, store: Path, rng: random.Random) -> None:
    """SIGKILL the sweep after 0 to 3 more committed runs and a random fraction of a run, so
    kills land in start-up and warm-up (0 runs: at a random time, or at the first commit),
    in solves and in commits, all through the sweep.  Every wait is bounded."""
    start, more = _rows(store), rng.randint(0, 3)
    deadline = time.monotonic() + (rng.uniform(0.0, 1.5) if more == 0 else 120.0)
    while _rows(store) < start + max(more, 1) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.002)
    if more:
        time.sleep(rng.uniform(0.0, 0.03))
    proc.kill()
    proc.wait()


def test_a_sweep_killed_at_20_random_moments_ends_with_each_run_exactly_once(tmp_path):
    store = tmp_path / "runs.sqlite"
    marker = uuid.uuid4().hex
    env = {**os.environ, "GTSPBENCH_DURABILITY": marker}
    rng = random.Random(20)
    rows = []
    for _ in range(KILLS):
        proc = _start(store, env)
        _kill_at_a_random_moment(proc, store, rng)
        deadline = time.monotonic() + 10
        while marked_processes(marker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert marked_processes(marker) == [], f"a worker process outlived its killed sweep {rows}"
        rows.append(_checked_rows(store))
    assert rows == sorted(rows) and len(set(rows)) > KILLS // 2, rows  # it progressed ...
    assert rows[-1] < DURABILITY_RUNS, rows  # ... and every kill interrupted it
    subprocess.run(
        [sys.executable, "-c", SWEEP, str(store)],
        cwd=TESTS.parent,
        env=env,
        check=True,
        stdout=subprocess.DEVNULL,
        timeout=300,
    )
    with Store(store) as s:
        runs = s.runs()
    hashes = runs.groupby("solver")["config_hash"].nunique()
    assert (hashes == 1).all(), f"solver code changed while the test ran: {hashes.to_dict()}"
    assert _checked_rows(store) == DURABILITY_RUNS, rows
    assert set(runs["status"]) == {"ok"}
    assert len(runs.groupby(["instance", "solver", "seed", "budget"])) == DURABILITY_RUNS


def test_the_store_is_in_wal_mode(tmp_path):
    with Store(tmp_path / "s.sqlite"):
        pass
    conn = sqlite3.connect(tmp_path / "s.sqlite")
    assert conn.execute("PRAGMA journal_mode").fetchone() == ("wal",)
    conn.close()


OLD_SCHEMA = """CREATE TABLE runs (id INTEGER PRIMARY KEY AUTOINCREMENT, family TEXT NOT NULL,
    instance TEXT NOT NULL, n INTEGER, m INTEGER, solver TEXT NOT NULL, solver_name TEXT NOT NULL,
    solver_version TEXT NOT NULL, options TEXT NOT NULL, seed INTEGER NOT NULL, budget TEXT NOT NULL,
    time_limit REAL, work_limit INTEGER, config_hash TEXT NOT NULL, tour TEXT, cost REAL,
    lower_bound REAL, status TEXT NOT NULL, message TEXT, wall_s REAL, cpu_s REAL, metadata TEXT,
    machine TEXT, created_at TEXT NOT NULL,
    UNIQUE (family, instance, solver, seed, budget, config_hash));
INSERT INTO runs (family, instance, solver, solver_name, solver_version, options, seed, budget,
    config_hash, status, created_at) VALUES ('n20-m4', 'n20-m4-000', 'old', 'old', '1', '{}', 0,
    'default', 'h', 'failed', '2026-01-01');"""


def test_a_schema_1_store_is_rebuilt_with_the_instance_hash_in_its_key(tmp_path):
    path = tmp_path / "old.sqlite"
    conn = sqlite3.connect(path)
    conn.executescript(OLD_SCHEMA)
    conn.commit()
    conn.close()
    with Store(path) as store:
        assert store.keys() == {("n20-m4", "n20-m4-000", "old", 0, "default", "h", "")}
        assert len(KEY_COLUMNS) == 7
    sql = sqlite3.connect(path).execute("SELECT sql FROM sqlite_master WHERE name = 'runs'").fetchone()[0]
    assert "instance_hash)" in sql


def _schema_2_store(path: Path, solver_names: list[str]) -> None:
    """A store as gtspbench wrote it before each row recorded its solver's kind."""
    conn = sqlite3.connect(path)
    conn.executescript(SCHEMA.replace("    solver_kind TEXT,\n", ""))
    for i, name in enumerate(solver_names):
        conn.execute(
            "INSERT INTO runs (family, instance, solver, solver_name, solver_version, options, seed, budget, "
            "config_hash, status, created_at) VALUES ('n20-m4', 'n20-m4-000', ?, ?, '1', '{}', 0, 'default', "
            "'h', 'failed', ?)",
            (name, name, f"2026-01-0{i + 1}"),
        )
    conn.execute("PRAGMA user_version = 2")
    conn.commit()
    conn.close()


SCHEMA_2_KINDS = {"exact": "exact", "insertion": "anytime", "command": "external", "external": "external", "gone": None}


@needs("highspy")
def test_a_schema_2_store_opens_with_each_rows_kind_filled_from_its_solver_class(tmp_path):
    path = tmp_path / "v2.sqlite"
    _schema_2_store(path, list(SCHEMA_2_KINDS))
    with Store(path, readonly=True) as store:  # read only: filled as it is read, the file untouched
        assert dict(zip(store.runs()["solver_name"], store.runs()["solver_kind"])) == SCHEMA_2_KINDS
    assert "solver_kind" not in {r[1] for r in sqlite3.connect(path).execute("PRAGMA table_info(runs)")}
    with Store(path):  # opened for writing: migrated in place
        pass
    conn = sqlite3.connect(path)
    stored = dict(conn.execute("SELECT solver_name, solver_kind FROM runs"))
    assert conn.execute("PRAGMA user_version").fetchone() == (SCHEMA_VERSION,) == (3,)
    conn.close()
    assert stored == SCHEMA_2_KINDS  # "gone" is installed nowhere: NULL, filled if it ever is


def test_the_runs_table_is_the_run_records_fields_new_or_migrated(tmp_path):
    _schema_2_store(tmp_path / "v2.sqlite", ["exact"])
    for path in (tmp_path / "new.sqlite", tmp_path / "v2.sqlite"):
        with Store(path):
            pass
        columns = [r[1] for r in sqlite3.connect(path).execute("PRAGMA table_info(runs)")]
        assert columns == ["id", *ROW_COLUMNS] == ["id", *(f.name for f in fields(RunRecord))]


def test_a_neural_solvers_rows_are_neural(tmp_path):
    pytest.importorskip("torch")
    path = tmp_path / "v2.sqlite"
    _schema_2_store(path, ["mmfl", "pomo"])
    with Store(path) as store:
        assert store.runs()["solver_kind"].tolist() == ["neural", "neural"]


def test_an_older_store_gains_the_new_columns_and_keeps_its_rows(tmp_path):
    path = tmp_path / "old.sqlite"
    conn = sqlite3.connect(path)
    conn.executescript(OLD_SCHEMA)
    conn.close()
    sweep = Sweep(load_collection("n20-m4", "0"), [SolverSpec("fault-first-vertex")])
    with Store(path) as store:
        run_sweep(sweep, store, progress=False)
        runs = store.runs()
    assert list(runs["solver"]) == ["old", "fault-first-vertex"]
    assert runs["environment"].isna().tolist() == [True, False]
    assert runs["backend"].isna().tolist() == [True, False] and runs["backend"][1] == "local"


def test_rows_record_versions_cpu_and_threads_and_every_table_prints_them(tmp_path):
    sweep = Sweep(load_collection("n20-m4", "0-1") + load_collection("uniform", "0"), [SolverSpec("insertion")])
    with Store(tmp_path / "s.sqlite") as store:
        run_sweep(sweep, store, progress=False)
        runs = store.runs()
        files = write_report(runs, tmp_path / "tables")
    env = json.loads(runs["environment"][0])
    assert set(env["versions"]) == {
        "python",
        "numpy",
        "torch",
        "ortools",
        "elkai",
        "numba",
        "highspy",
        "pyvrp",
        "gtspbench",
    }
    assert env["versions"]["numpy"] and env["versions"]["gtspbench"]
    assert {"OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "numba_threads", "torch_threads"} <= set(env["threads"])
    assert env["threads"]["numba_threads"] >= 1  # insertion's kernels loaded numba
    machine = json.loads(runs["machine"][0])
    assert machine["cpu"] and machine["host"]
    assert runs["worker"][0].startswith(f"local {machine['host']} pid ")
    tables = [f for f in files if f.suffix in (".md", ".tex") and f.stem.startswith("table")]
    assert len(tables) == 4  # tables 1 and 3, Markdown and LaTeX
    for f in tables:
        text = f.read_text()
        assert "Hardware: " in text and f"numpy {env['versions']['numpy']}" in text
        assert "threads: " in text
