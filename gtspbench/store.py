"""The SQLite result store: one row per run, committed as soon as the run ends (WAL mode).

Schema (stable; documented in the README), derived from the fields of :class:`RunRecord`.
Table ``runs``:

=============== ======= ==============================================================
column          type    meaning
=============== ======= ==============================================================
id              INTEGER row id
family          TEXT    family name, or ``gtsplib``
instance        TEXT    instance name (unique within its family)
n, m            INTEGER vertices and clusters, the depot's included
solver          TEXT    solver label (name, plus options when given: ``lkh:preset=best``)
solver_name     TEXT    registry name
solver_version  TEXT    the solver class's version string
options         TEXT    JSON of the solver options
seed            INTEGER harness seed
budget          TEXT    budget label as requested (``t=2s``, ``tpc=0.05s``, ``w=1000``)
time_limit      REAL    the resolved time limit in seconds (NULL: none)
work_limit      INTEGER the resolved work limit (NULL: none)
config_hash     TEXT    the solver's identity: name, declared version, options and code hash
                        (:mod:`gtspbench.identity.run_key`)
tour            TEXT    JSON list of vertex indices (0-based), validated; NULL without tour
cost            REAL    tour cost recomputed by the core; NULL without tour
lower_bound     REAL    a proven lower bound, when the solver gives one
status          TEXT    ok, optimal, feasible, timeout, failed, unsupported, killed, harness
message         TEXT    why a run failed, or a note
wall_s, cpu_s   REAL    wall-clock and CPU seconds of the solve (warm-up excluded)
metadata        TEXT    JSON of solver metadata
machine         TEXT    JSON: host, CPU model, platform of the worker that solved it
created_at      TEXT    ISO-8601 UTC time the row was written
environment     TEXT    JSON: ``versions`` (python, numpy, torch, ortools, elkai, numba,
                        highspy, pyvrp, the gtspbench commit) and ``threads`` (thread
                        variables, numba and torch thread counts) in the worker
backend         TEXT    ``local`` or ``dask``: how the run was executed
worker          TEXT    which worker process ran it (backend, host, pid)
instance_hash   TEXT    hash of the instance's content (costs, clusters, depot, coordinates)
files_hash      TEXT    provenance: the full bytes of the solver's files (comments included)
solver_kind     TEXT    anytime, neural, exact or external (:class:`~gtspbench.solver_api.SolverKind`);
                        NULL where the solver was not installed when the row was filled
=============== ======= ==============================================================

A run is identified by (family, instance, solver, seed, budget, config_hash, instance_hash),
:data:`KEY_COLUMNS`; a sweep skips
identities already stored, which is what makes it resumable; a ``harness`` row (the harness,
not the solver, could not run it) does not count as stored: a rerun retries it and its new
row replaces the old.  Each run is its own committed
transaction in WAL mode, so a process killed at any moment leaves whole rows only.  Columns
after ``created_at`` were added later: opening an older store adds them (NULL in old rows);
a store of schema 1 (no instance hash in its key) is rebuilt in schema 2 when opened for
writing, its rows keeping an empty instance hash until ``gtspbench identity rekey`` fills it;
a store of schema 2 (no solver kind) gets each row's kind from its solver's class.

A store is input: opening one (for reading or writing) first proves it is gtspbench's --
intact, a ``user_version`` no newer than :data:`SCHEMA_VERSION`, and exactly our schema
(:func:`foreign_schema`: no trigger, view, table, index, column or constraint we did not
create) -- and refuses any other with one line, before a sweep solves anything.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
from collections.abc import Iterable
from dataclasses import dataclass, field, fields
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any
from urllib.parse import quote

from gtspbench import registry
from gtspbench.errors import GtspbenchError
from gtspbench.solver_api import SolverKind, Status

if TYPE_CHECKING:
    import pandas as pd

_SQLITE_MAGIC = b"SQLite format 3\x00"


class StoreError(GtspbenchError):
    """A store path that cannot be used: names the path and why, in one line."""


KEY_COLUMNS = ("family", "instance", "solver", "seed", "budget", "config_hash", "instance_hash")
RETRIED_STATUS = Status.HARNESS.value  # rows a rerun retries (and replaces)
SCHEMA_VERSION = 3  # PRAGMA user_version; 2: the instance hash is part of a run's key; 3: solver_kind


def _sql(declaration: str, *, encoded: bool = False, added: bool = False) -> dict[str, Any]:
    """The metadata of a :class:`RunRecord` field: its column's SQL declaration, whether it
    holds JSON (``encoded``), and whether it came after the first schema (``added``: older
    stores get it when opened)."""
    return {"sql": declaration, "json": encoded, "added": added}


@dataclass
class RunRecord:
    """One row of ``runs``, and the one definition of its columns: the table's schema, the
    export's header and the encoding of a row all derive from these fields, in this order."""

    family: str = field(metadata=_sql("TEXT NOT NULL"))
    instance: str = field(metadata=_sql("TEXT NOT NULL"))
    n: int = field(metadata=_sql("INTEGER"))
    m: int = field(metadata=_sql("INTEGER"))
    solver: str = field(metadata=_sql("TEXT NOT NULL"))
    solver_name: str = field(metadata=_sql("TEXT NOT NULL"))
    solver_version: str = field(metadata=_sql("TEXT NOT NULL"))
    options: dict[str, Any] = field(metadata=_sql("TEXT NOT NULL", encoded=True))
    seed: int = field(metadata=_sql("INTEGER NOT NULL"))
    budget: str = field(metadata=_sql("TEXT NOT NULL"))
    time_limit: float | None = field(metadata=_sql("REAL"))
    work_limit: int | None = field(metadata=_sql("INTEGER"))
    config_hash: str = field(metadata=_sql("TEXT NOT NULL"))
    tour: list[int] | None = field(metadata=_sql("TEXT", encoded=True))
    cost: float | None = field(metadata=_sql("REAL"))
    lower_bound: float | None = field(metadata=_sql("REAL"))
    status: str = field(metadata=_sql("TEXT NOT NULL"))
    message: str = field(metadata=_sql("TEXT"))
    wall_s: float = field(metadata=_sql("REAL"))
    cpu_s: float = field(metadata=_sql("REAL"))
    metadata: dict[str, Any] = field(metadata=_sql("TEXT", encoded=True))
    machine: dict[str, Any] = field(metadata=_sql("TEXT", encoded=True))
    created_at: str = field(default="", metadata=_sql("TEXT NOT NULL"))  # "": stamped when stored
    environment: dict[str, Any] = field(default_factory=dict, metadata=_sql("TEXT", encoded=True, added=True))
    backend: str = field(default="local", metadata=_sql("TEXT", added=True))
    worker: str = field(default="", metadata=_sql("TEXT", added=True))
    instance_hash: str = field(default="", metadata=_sql("TEXT NOT NULL DEFAULT ''", added=True))
    files_hash: str = field(default="", metadata=_sql("TEXT", added=True))
    # a SolverKind value; None: the registry's (Store.add fills it), NULL where not installed
    solver_kind: str | None = field(default=None, metadata=_sql("TEXT", added=True))

    @property
    def key(self) -> RunKey:
        return tuple(getattr(self, c) for c in KEY_COLUMNS)


RunKey = tuple[Any, ...]  # KEY_COLUMNS
ROW_COLUMNS = tuple(f.name for f in fields(RunRecord))
# columns added after the first schema: (name, declaration); older stores get them on opening
ADDED_COLUMNS = tuple((f.name, f.metadata["sql"]) for f in fields(RunRecord) if f.metadata["added"])
FIRST_COLUMNS = tuple(f.name for f in fields(RunRecord) if not f.metadata["added"])  # every store has them
SOLVER_KINDS = tuple(k.value for k in SolverKind)

SCHEMA = (
    "CREATE TABLE IF NOT EXISTS runs (\n    id INTEGER PRIMARY KEY AUTOINCREMENT,\n"
    + "".join(f"    {f.name} {f.metadata['sql']},\n" for f in fields(RunRecord))
    + f"    UNIQUE ({', '.join(KEY_COLUMNS)})\n);\n"
    + "CREATE INDEX IF NOT EXISTS runs_instance ON runs (family, instance);\n"
)


# rows made from a tree with uncommitted changes: provisional, never a committed study's; a
# rerun from a clean tree replaces them (the commit is recorded as ``<sha>+dirty``)
def _dirty_row(table: str = "") -> str:
    return f"COALESCE({table}environment, '') LIKE '%+dirty\"%'"


def encoded_row(rec: RunRecord) -> tuple[Any, ...]:
    """``rec`` as the values of :data:`ROW_COLUMNS`: JSON columns encoded (sorted keys), the
    time it is stored stamped, the solver's kind filled from the registry when not given."""
    values = []
    for f in fields(RunRecord):
        value = getattr(rec, f.name)
        if f.metadata["json"] and value is not None:
            value = json.dumps(value, sort_keys=True, default=str)
        values.append(value)
    row = dict(zip(ROW_COLUMNS, values))
    row["created_at"] = rec.created_at or datetime.now(timezone.utc).isoformat()
    if row["solver_kind"] is None:
        kind = registry.kind_of(rec.solver_name)
        row["solver_kind"] = None if kind is None else kind.value
    return tuple(row.values())


def decoded(text: Any) -> Any:
    """The value of a JSON column's cell; None for NULL (or a missing value of a frame).
    Raises ``ValueError`` when the text is not JSON."""
    if text is None or (isinstance(text, float) and math.isnan(text)):
        return None
    if not isinstance(text, str):
        raise ValueError(f"not JSON text: {type(text).__name__}")
    return json.loads(text)


def decoded_mapping(text: Any) -> dict[str, Any]:
    """A JSON column's mapping (metadata, machine, environment, options): {} when empty,
    malformed or not a mapping -- a stored row is outside data, and a reader only looks keys up."""
    if isinstance(text, dict):
        return text
    try:
        value = json.loads(text) if isinstance(text, str) and text else None
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


def with_kinds(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with every ``solver_kind`` known here filled in: rows of a store or export made
    before the column existed, or by a gtspbench without the solver installed, get their solver
    class's kind (None where it still is not installed)."""
    import pandas as pd  # imported here, as in Store.runs

    present = runs.get("solver_kind")
    if present is not None and present.notna().all():
        return runs
    if present is None:
        present = pd.Series(None, index=runs.index, dtype=object)
    kinds: dict[str, str | None] = {}
    filled: list[str | None] = []
    for kind, name in zip(present, runs["solver_name"]):
        if isinstance(kind, str):
            filled.append(kind)
            continue
        if name not in kinds:
            known = registry.kind_of(str(name))
            kinds[name] = None if known is None else known.value
        filled.append(kinds[name])
    return runs.assign(solver_kind=pd.Series(filled, index=runs.index, dtype=object))


def _insert_sql(columns: Iterable[str]) -> str:
    """Insert a row unless its identity is stored; a stored ``harness`` row is replaced, and so
    is a row of a dirty tree by one of a clean tree."""
    names = list(columns)
    updates = ", ".join(f"{c} = excluded.{c}" for c in names if c not in KEY_COLUMNS)
    return (
        f"INSERT INTO runs ({', '.join(names)}) VALUES ({', '.join('?' * len(names))}) "
        f"ON CONFLICT ({', '.join(KEY_COLUMNS)}) DO UPDATE SET {updates} "
        f"WHERE runs.status = '{RETRIED_STATUS}' "
        f"OR ({_dirty_row('runs.')} AND NOT {_dirty_row('excluded.')})"
    )


_OUR_TABLES = {"runs", "sqlite_sequence"}  # sqlite_sequence: AUTOINCREMENT's counter
_KEY_OF_SCHEMA_1 = KEY_COLUMNS[:-1]  # migrated to schema 2 when opened for writing


def _expected_columns() -> dict[str, tuple[Any, ...]]:
    """name -> (type, not null, default, primary key, hidden) of each column SCHEMA makes."""
    conn = sqlite3.connect(":memory:")
    try:
        conn.executescript(SCHEMA)
        return {r[1]: tuple(r[2:]) for r in conn.execute("PRAGMA table_xinfo(runs)")}
    finally:
        conn.close()


def foreign_schema(conn: sqlite3.Connection) -> str:
    """Why the store behind ``conn`` is not one gtspbench made, or "" when it is.

    A store is input like any other: one made elsewhere can carry a trigger that rewrites
    validated costs as rows are inserted, a view, an index or constraint that makes inserts
    fail (only after the solving), or columns of a newer schema.  So its schema must be ours
    exactly: the ``runs`` table's columns (any prefix of the schema's history), its unique
    run key, our one index, and nothing else."""
    extra = [
        f"{kind} {name!r}"
        for kind, name in conn.execute(
            "SELECT type, name FROM sqlite_master WHERE type IN ('trigger', 'view') "
            "OR (type = 'table' AND name NOT LIKE 'sqlite_stat%' AND name NOT IN (?, ?))",
            tuple(_OUR_TABLES),
        )
    ]
    if extra:
        return f"it has {', '.join(extra[:3])}, which gtspbench never creates"
    expected = _expected_columns()
    for _, name, *spec in conn.execute("PRAGMA table_xinfo(runs)"):
        if name not in expected:
            return f"its runs table has a column {name[:40]!r} this gtspbench does not know (newer?)"
        if tuple(spec) != expected[name]:
            return f"its runs column {name!r} is not declared as gtspbench declares it"
    sql = conn.execute("SELECT sql FROM sqlite_master WHERE name = 'runs'").fetchone()[0]
    body, _, options = sql.upper().rpartition(")")
    if options.strip() or any(
        word in body.replace(",", " ").replace("(", " ").split()
        for word in ("CHECK", "REFERENCES", "COLLATE", "GENERATED")
    ):
        return "its runs table has constraints or options gtspbench never declares"
    keys = []
    for _, name, unique, origin, partial in conn.execute("PRAGMA index_list(runs)"):
        columns = tuple(r[2] for r in conn.execute(f"PRAGMA index_info({_quoted(name)})"))
        if name == "runs_instance" and not unique and columns == ("family", "instance"):
            continue
        if not (unique and origin == "u" and not partial):
            return f"its runs table has an index {name[:40]!r} gtspbench never creates"
        keys.append(columns)
    if keys not in ([KEY_COLUMNS], [_KEY_OF_SCHEMA_1]):
        return "its runs table lacks gtspbench's unique run key"
    return ""


def _quoted(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


class Store:
    """A results database; safe for several processes writing at once (WAL, busy timeout).

    ``readonly`` opens an existing store for reading only (reports): it works in a folder
    the user cannot write to.  Any path that is not a usable store -- a directory, a folder
    that cannot be created or written, an empty, corrupt or foreign file -- raises
    :class:`StoreError`, before anything is written."""

    def __init__(self, path: str | Path, readonly: bool = False):
        self.path = Path(path)
        self.readonly = readonly
        self._check_path()
        try:
            self._conn = self._connect()
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot open the store: {exc}" + self._hint()) from None
        try:
            self._check_contents()
            if not readonly:
                self._conn.execute("PRAGMA journal_mode=WAL")
                self._conn.execute("PRAGMA synchronous=NORMAL")
                self._migrate()
                self._conn.executescript(SCHEMA)
                self._add_missing_columns()
                self._fill_kinds()
                self._conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        except sqlite3.Error as exc:
            self._conn.close()
            raise StoreError(f"{self.path}: not a usable gtspbench store: {exc}" + self._hint()) from None
        except StoreError:
            self._conn.close()
            raise

    def _hint(self) -> str:
        if not self.readonly and not os.access(self.path.parent, os.W_OK):
            return f" (the folder {self.path.parent} is not writable)"
        return ""

    def _check_path(self) -> None:
        p = self.path
        if p.is_dir():
            raise StoreError(f"{p}: is a directory; give the store's file name, e.g. {p / 'gtspbench.sqlite'}")
        if p.exists():
            if not p.is_file():
                raise StoreError(f"{p}: not a regular file")
            try:
                with p.open("rb") as fh:
                    head = fh.read(len(_SQLITE_MAGIC))
            except OSError as exc:
                raise StoreError(f"{p}: cannot read: {exc.strerror}") from None
            if not head and self.readonly:
                raise StoreError(f"{p}: empty file (0 bytes): no runs stored yet, not a store to read")
            # (written, a 0-byte file is a store another sweep has just created: SQLite
            # writes nothing until its first table, so it is taken as a new store)
            if head and head != _SQLITE_MAGIC:
                raise StoreError(f"{p}: not an SQLite database (a gtspbench store is one)")
        elif self.readonly:
            raise StoreError(f"{p}: no such store; run `gtspbench run` first")
        else:
            try:
                p.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise StoreError(f"{p}: cannot create its folder {p.parent}: {exc.strerror}") from None

    def _connect(self) -> sqlite3.Connection:
        if not self.readonly:
            return sqlite3.connect(self.path, timeout=120, isolation_level=None)
        uri = f"file:{quote(str(self.path.resolve()))}?mode=ro"
        conn = sqlite3.connect(uri, uri=True, timeout=120, isolation_level=None)
        try:
            conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
            return conn
        except sqlite3.OperationalError:  # WAL in a read-only folder: no -shm to create
            conn.close()
            return sqlite3.connect(uri + "&immutable=1", uri=True, isolation_level=None)

    def _check_contents(self) -> None:
        """A store file must be intact and hold gtspbench's ``runs`` table (or nothing yet)."""
        check = self._conn.execute("PRAGMA quick_check").fetchone()
        if check is None or check[0] != "ok":
            raise StoreError(f"{self.path}: the database is damaged ({check[0] if check else '?'})")
        version = self._conn.execute("PRAGMA user_version").fetchone()[0]
        if version > SCHEMA_VERSION:
            raise StoreError(
                f"{self.path}: made by a newer gtspbench (store schema {version}; "
                f"this one knows schemas up to {SCHEMA_VERSION}): upgrade gtspbench"
            )
        tables = [r[0] for r in self._conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")]
        if "runs" not in tables:
            if tables or self.readonly:
                raise StoreError(
                    f"{self.path}: not a gtspbench store (no runs table"
                    + (f"; tables: {', '.join(sorted(tables)[:5])}" if tables else "")
                    + ")"
                )
            return
        present = {row[1] for row in self._conn.execute("PRAGMA table_info(runs)")}
        missing = [c for c in FIRST_COLUMNS if c not in present]
        if missing:
            raise StoreError(f"{self.path}: not a gtspbench store (its runs table lacks {', '.join(missing[:5])})")
        problem = foreign_schema(self._conn)
        if problem:
            raise StoreError(f"{self.path}: not a store gtspbench made: {problem}; refused before anything runs")

    def _migrate(self) -> None:
        """Schema 1 -> 2: rebuild ``runs`` with the instance hash in its unique key (SQLite
        cannot change a table's constraint in place); one transaction, so never half done."""
        row = self._conn.execute("SELECT sql FROM sqlite_master WHERE type = 'table' AND name = 'runs'").fetchone()
        if row is None or "instance_hash" in row[0]:
            return
        self._add_missing_columns()
        present = [r[1] for r in self._conn.execute("PRAGMA table_info(runs)")]
        kept = ", ".join(c for c in present if c in ("id", *ROW_COLUMNS))
        self._conn.execute("BEGIN IMMEDIATE")
        try:
            self._conn.execute("ALTER TABLE runs RENAME TO runs_schema1")
            self._conn.execute("DROP INDEX IF EXISTS runs_instance")
            for statement in filter(str.strip, SCHEMA.split(";")):  # not executescript: it commits
                self._conn.execute(statement)
            self._conn.execute(f"INSERT INTO runs ({kept}) SELECT {kept} FROM runs_schema1")
            self._conn.execute("DROP TABLE runs_schema1")
            self._conn.execute("COMMIT")
        except BaseException:
            self._conn.execute("ROLLBACK")
            raise

    def _add_missing_columns(self) -> None:
        present = {row[1] for row in self._conn.execute("PRAGMA table_info(runs)")}
        for name, kind in ADDED_COLUMNS:
            if name not in present:
                try:
                    self._conn.execute(f"ALTER TABLE runs ADD COLUMN {name} {kind}")
                except sqlite3.OperationalError as exc:  # another process added it first
                    if "duplicate column" not in str(exc):
                        raise

    def _fill_kinds(self) -> None:
        """Schema 2 -> 3: give the rows stored without a solver kind their solver class's
        (:func:`gtspbench.registry.kind_of`); rows of a solver not installed here keep NULL."""
        names = [r[0] for r in self._conn.execute("SELECT DISTINCT solver_name FROM runs WHERE solver_kind IS NULL")]
        kinds = [(kind.value, name) for name in names if (kind := registry.kind_of(name)) is not None]
        if kinds:
            self._conn.execute("BEGIN IMMEDIATE")
            try:
                self._conn.executemany(
                    "UPDATE runs SET solver_kind = ? WHERE solver_name = ? AND solver_kind IS NULL", kinds
                )
                self._conn.execute("COMMIT")
            except BaseException:
                self._conn.execute("ROLLBACK")
                raise

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def add(self, rec: RunRecord) -> bool:
        """Insert one run in its own transaction; False if its identity was already stored
        (a stored ``harness`` row is replaced instead)."""
        cur = self._conn.execute(_insert_sql(ROW_COLUMNS), encoded_row(rec))
        return cur.rowcount == 1

    def import_runs(self, runs: pd.DataFrame) -> int:
        """Insert the rows of an export (``gtspbench export``), oldest first, keeping their
        ``created_at``; rows whose identity is stored already are skipped.  Returns how many
        were new.  Merging exports of several stores is importing each of them."""
        unknown = [str(c) for c in runs.columns if c != "id" and c not in ROW_COLUMNS]
        if unknown:  # never pasted into SQL: only the schema's own names are
            raise StoreError(
                f"{self.path}: the export has columns that are not the store's: "
                f"{', '.join(repr(c)[:60] for c in unknown[:3])}"
            )
        runs = with_kinds(runs)
        runs = runs.assign(instance_hash=runs["instance_hash"].fillna("") if "instance_hash" in runs else "")
        columns = [c for c in ROW_COLUMNS if c in runs.columns]
        ordered = runs.sort_values(["created_at", "id"] if "id" in runs else ["created_at"])
        rows = ordered[columns].astype(object).where(ordered[columns].notna(), None)
        before = self._conn.total_changes
        self._conn.execute("BEGIN")
        try:
            self._conn.executemany(_insert_sql(columns), rows.itertuples(index=False))
            self._conn.execute("COMMIT")
        except BaseException:
            self._conn.execute("ROLLBACK")
            raise
        return self._conn.total_changes - before

    def set_identities(self, rows: Iterable[tuple[str, str, str, int]]) -> None:
        """Set (config_hash, instance_hash, files_hash) of rows by id, in one transaction
        (``gtspbench identity rekey``)."""
        self._conn.execute("BEGIN IMMEDIATE")
        try:
            self._conn.executemany(
                "UPDATE runs SET config_hash = ?, instance_hash = ?, files_hash = ? WHERE id = ?", rows
            )
            self._conn.execute("COMMIT")
        except BaseException:
            self._conn.execute("ROLLBACK")
            raise

    def wall_times(self) -> dict[tuple[str, str, str], list[tuple[str, int, float]]]:
        """(solver label, family, budget) -> (instance, vertices, wall seconds) of each stored
        run (for estimates)."""
        out: dict[tuple[str, str, str], list[tuple[str, int, float]]] = {}
        for solver, family, budget, instance, n, wall in self._conn.execute(
            "SELECT solver, family, budget, instance, n, wall_s FROM runs WHERE wall_s IS NOT NULL"
        ):
            out.setdefault((solver, family, budget), []).append((str(instance), int(n), float(wall)))
        return out

    def keys(self, dirty: bool = True) -> set[RunKey]:
        """Identities of every stored run a sweep skips: all but ``harness`` rows, and, for a
        sweep from a clean tree (``dirty=False``), all but rows made from a dirty tree, which
        its runs then replace."""
        where = "" if dirty else f" AND NOT {_dirty_row()}"
        rows = self._conn.execute(
            f"SELECT {', '.join(KEY_COLUMNS)} FROM runs WHERE status != ?" + where, (RETRIED_STATUS,)
        ).fetchall()
        return {tuple(r) for r in rows}

    def runs(self, families: Iterable[str] | None = None, solvers: Iterable[str] | None = None) -> pd.DataFrame:
        """All runs (optionally of some families / solver labels) as a DataFrame."""
        sql, args, where = "SELECT * FROM runs", [], []
        for col, values in (("family", families), ("solver", solvers)):
            if values is not None:
                values = list(values)
                where.append(f"{col} IN ({', '.join('?' * len(values))})")
                args += values
        if where:
            sql += " WHERE " + " AND ".join(where)
        import pandas as pd  # imported here: a sweep that only writes starts faster

        return with_kinds(pd.read_sql_query(sql + " ORDER BY id", self._conn, params=args))
