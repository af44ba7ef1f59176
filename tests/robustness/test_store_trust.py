"""Issue 31, part 6: a store proves it is gtspbench's before anything runs.  A store made
elsewhere -- a trigger that rewrites validated costs, a view, a newer schema, an index or a
constraint that makes inserts fail after the solving -- is refused with one line."""

import sqlite3

import pytest
from test_durability import OLD_SCHEMA

from gtspbench import cli
from gtspbench.store import SCHEMA_VERSION, Store, StoreError

TAMPERING = {
    "trigger": (
        "CREATE TRIGGER cheaper AFTER INSERT ON runs BEGIN UPDATE runs SET cost = cost / 2 WHERE id = NEW.id; END",
        "trigger 'cheaper'",
    ),
    "view": ("CREATE VIEW best AS SELECT * FROM runs", "view 'best'"),
    "table": ("CREATE TABLE notes (text TEXT)", "table 'notes'"),
    "index": ("CREATE UNIQUE INDEX one_per_solver ON runs (solver)", "index 'one_per_solver'"),
    "column": ("ALTER TABLE runs ADD COLUMN energy_j REAL NOT NULL DEFAULT 0", "column 'energy_j'"),
    "newer schema": (f"PRAGMA user_version = {SCHEMA_VERSION + 1}", "made by a newer gtspbench"),
}


def _store(path, sql: str | None = None):
    Store(path).close()
    conn = sqlite3.connect(path)
    if sql:
        conn.execute(sql)
    conn.commit()
    conn.close()
    return path


@pytest.mark.parametrize("kind", sorted(TAMPERING))
@pytest.mark.parametrize("readonly", [False, True])
def test_a_tampered_store_is_refused_when_opened(kind, readonly, tmp_path):
    sql, why = TAMPERING[kind]
    path = _store(tmp_path / "s.sqlite", sql)
    with pytest.raises(StoreError, match=why):
        Store(path, readonly=readonly)


@pytest.mark.parametrize(
    "table",
    [
        "CREATE TABLE runs (id INTEGER PRIMARY KEY, family TEXT NOT NULL, instance TEXT NOT NULL, "
        "n INTEGER, m INTEGER, solver TEXT NOT NULL, solver_name TEXT NOT NULL, solver_version TEXT "
        "NOT NULL, options TEXT NOT NULL, seed INTEGER NOT NULL, budget TEXT NOT NULL, time_limit "
        "REAL, work_limit INTEGER, config_hash TEXT NOT NULL, tour TEXT, cost REAL CHECK (cost > 1e9), "
        "lower_bound REAL, status TEXT NOT NULL, message TEXT, wall_s REAL, cpu_s REAL, metadata TEXT, "
        "machine TEXT, created_at TEXT NOT NULL, UNIQUE (family, instance, solver, seed, budget, "
        "config_hash))",
        OLD_SCHEMA.split(";")[0].replace("cost REAL", "cost TEXT"),
        OLD_SCHEMA.split(";")[0].replace(",\n    UNIQUE (family, instance, solver, seed, budget, config_hash)", ""),
        OLD_SCHEMA.split(";")[0] + " STRICT",
    ],
)
def test_a_runs_table_declared_otherwise_is_refused(table, tmp_path):
    conn = sqlite3.connect(tmp_path / "s.sqlite")
    conn.execute(table)
    conn.commit()
    conn.close()
    with pytest.raises(StoreError, match="not a store gtspbench made"):
        Store(tmp_path / "s.sqlite")


def test_our_own_stores_old_and_new_are_accepted(tmp_path):
    path = _store(tmp_path / "new.sqlite")
    Store(path, readonly=True).close()
    conn = sqlite3.connect(tmp_path / "old.sqlite")
    conn.executescript(OLD_SCHEMA)
    conn.execute("ANALYZE")  # statistics tables are SQLite's, not a foreign schema
    conn.close()
    Store(tmp_path / "old.sqlite", readonly=True).close()
    Store(tmp_path / "old.sqlite").close()  # migrated to schema 2
    Store(tmp_path / "old.sqlite").close()


def test_a_sweep_into_a_foreign_store_fails_in_one_line_before_solving(tmp_path, monkeypatch, capsys):
    from gtspbench.run.execution import LocalBackend

    def never(*args, **kwargs):
        raise AssertionError("a worker ran for a refused store")

    monkeypatch.setattr(LocalBackend, "run", never)
    path = _store(tmp_path / "s.sqlite", TAMPERING["trigger"][0])
    before = path.read_bytes()
    status = cli.main(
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
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1 and "trigger 'cheaper'" in err
    assert path.read_bytes() == before
