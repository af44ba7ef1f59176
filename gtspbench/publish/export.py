"""The run export (``results/runs.csv.gz``): read as untrusted input, written so that no run
is ever lost by writing it.

Reading (:func:`read_export`, behind both ``gtspbench import`` and ``gtspbench rebuild``)
trusts nothing in the file: its columns must be the store's, sizes are capped, and every row
is checked before it can reach a store or a table -- a known family and instance whose
content hash matches, a status the harness writes, finite non-negative numbers, and a tour
that is re-validated against the instance with its cost recomputed.  A bad row is refused
with one line naming its line in the file and the problem; nothing of the file is used then.

The file is written beside its target under a temporary name, flushed to disk and renamed
over the target, so a process killed at any moment leaves the previous export whole.  An
export never silently shrinks the record: when the file it would replace holds runs (by
run and time stored) that the new one lacks -- a fresh store exported over the committed runs -- it is
refused with one line unless ``force`` is given.  (Merging is ``gtspbench import`` first.)
"""

from __future__ import annotations

import csv
import gzip
import io
import math
import os
import tempfile
import zlib
from dataclasses import fields
from pathlib import Path
from typing import Any

import pandas as pd

from gtspbench import registry
from gtspbench.errors import ConfigError, FormatError, GtspbenchError, InvalidTourError
from gtspbench.identity.run_key import instance_hash
from gtspbench.instance import Instance
from gtspbench.instances import datasets
from gtspbench.instances.collections import GTSPLIB
from gtspbench.instances.families import ALL_FAMILIES
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.paths import gtsplib_dir
from gtspbench.run.file_paths import input_file, output_file
from gtspbench.run.limits import MAX_COUNT
from gtspbench.solver_api import Status
from gtspbench.store import KEY_COLUMNS, ROW_COLUMNS, SOLVER_KINDS, RunRecord, decoded, with_kinds

# columns read as text whatever they hold ("NA" is an instance name, not a missing value)
TEXT_COLUMNS = tuple(f.name for f in fields(RunRecord) if f.metadata["sql"].startswith("TEXT"))
# columns every row has (NOT NULL without a default)
REQUIRED_COLUMNS = tuple(f.name for f in fields(RunRecord) if f.metadata["sql"].endswith("NOT NULL"))

# a run as a record, whatever identity it is keyed by (re-keying changes config hashes)
RUN_COLUMNS = ("family", "instance", "solver", "seed", "budget", "created_at")


MAX_EXPORT_BYTES = 2 << 30  # decompressed: the committed export is about 60 MB
MAX_FIELD_CHARS = 1 << 20  # a tour of 20,000 vertices is about 120 KB; metadata with a trajectory less
MAX_ROWS = 5_000_000  # a hundred times the committed export
COST_RTOL = 1e-9  # a stored cost must be the recomputed one, to rounding
# integer columns: each value must fit SQLite's INTEGER (a seed of 2**70 does not)
INTEGER_COLUMNS = ("id", *(f.name for f in fields(RunRecord) if f.metadata["sql"].startswith("INTEGER")))
SQLITE_INTEGER = (-MAX_COUNT - 1, MAX_COUNT)


def _bounded_text(path: Path) -> io.StringIO:
    input_file(path)
    try:
        with path.open("rb") as raw:
            head = raw.read(2)
            raw.seek(0)
            stream = gzip.GzipFile(fileobj=raw) if head == b"\x1f\x8b" else raw
            data = stream.read(MAX_EXPORT_BYTES + 1)
    except (OSError, EOFError, zlib.error) as exc:
        raise FormatError(str(path), None, f"cannot read an export: {exc}") from None
    if len(data) > MAX_EXPORT_BYTES:
        raise FormatError(str(path), None, f"more than {MAX_EXPORT_BYTES >> 20} MiB of text: not an export")
    try:
        return io.StringIO(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise FormatError(str(path), None, f"not UTF-8 text at byte {exc.start}") from None


def read_export(path: Path, validate: bool = True) -> pd.DataFrame:
    """The runs of an export, as :meth:`gtspbench.store.Store.runs` gives a store's, each row
    checked (see the module docstring); names such as ``NA`` stay text."""
    text = _bounded_text(path)
    try:
        header = next(csv.reader([text.readline()]))
    except (StopIteration, csv.Error):
        raise FormatError(str(path), 1, "no header line") from None
    unknown = [c for c in header if c != "id" and c not in ROW_COLUMNS]
    if unknown:  # never pasted into SQL or used: only the schema's own names are
        raise FormatError(
            str(path), 1, "columns that are not the store's: " + ", ".join(repr(c[:40]) for c in unknown[:3])
        )
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing or len(set(header)) != len(header):
        raise FormatError(str(path), 1, f"the columns must include {', '.join(missing) or 'each name once'}")
    text.seek(0)
    try:
        runs = pd.read_csv(
            text,
            dtype={c: object for c in TEXT_COLUMNS if c in header},
            keep_default_na=False,
            na_values={c: [""] for c in header},
            low_memory=False,
        )
    except (ValueError, pd.errors.ParserError) as exc:
        raise FormatError(str(path), None, f"not a CSV export: {str(exc).splitlines()[0]}") from None
    if len(runs) > MAX_ROWS:
        raise FormatError(str(path), None, f"{len(runs)} rows: more than {MAX_ROWS}")
    for column in TEXT_COLUMNS:
        if column in runs:
            too_long = runs[column].fillna("").str.len() > MAX_FIELD_CHARS
            if too_long.any():
                raise FormatError(
                    str(path),
                    int(too_long.to_numpy().argmax()) + 2,
                    f"{column} longer than {MAX_FIELD_CHARS} characters",
                )
    if validate:  # before sorting: a row's position is its line in the file
        problem = first_bad_row(runs)
        if problem is not None:
            index, why = problem
            raise FormatError(str(path), index + 2, why)  # + header, 1-based
    if "id" in runs:
        runs = runs.sort_values("id", ignore_index=True, kind="stable")
    return with_kinds(runs)  # an export made before the column: each row gets its solver's kind


def first_bad_row(runs: pd.DataFrame) -> tuple[int, str] | None:
    """(row position, problem) of the first row that is not a run gtspbench could have
    stored, or None."""
    statuses = {s.value for s in Status}
    families = {*ALL_FAMILIES, GTSPLIB}
    instances = _Instances()
    kinds: dict[str, str | None] = {}
    row: Any  # an itertuples row: a field per column
    for position, row in enumerate(runs.itertuples(index=False)):
        r = row._asdict()
        name, family, status = r["instance"], r["family"], r["status"]
        if status not in statuses:
            return position, f"unknown status {str(status)[:20]!r}"
        if family not in families:
            return position, f"unknown family {str(family)[:20]!r}"
        problem = _kind_problem(r, kinds)
        if problem:
            return position, problem
        problem = _integer_problem(r)
        if problem:
            return position, problem
        for column in ("cost", "lower_bound", "wall_s", "cpu_s", "time_limit"):
            value = r.get(column)
            if value is None or (isinstance(value, float) and math.isnan(value)):
                continue
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                return position, f"{column} {str(value)[:20]} is not a finite non-negative number"
        instance = instances.get(str(family), str(name))
        if instance is None:
            return position, f"unknown instance {str(name)[:40]!r} of {family}"
        stored_hash = r.get("instance_hash")
        if isinstance(stored_hash, str) and stored_hash and stored_hash != instances.hash(instance):
            return position, f"instance hash {stored_hash[:16]} is not {name}'s content"
        has_tour = Status(status).has_tour
        tour_text, cost = r.get("tour"), r.get("cost")
        if not isinstance(tour_text, str):
            if has_tour and status != Status.TIMEOUT.value:
                return position, f"status {status} without a tour"
            if isinstance(cost, (int, float)) and not math.isnan(cost):
                return position, "a cost without a tour"
            continue
        if not has_tour:
            return position, f"a tour with status {status}"
        try:
            tour = decoded(tour_text)
            if not (isinstance(tour, list) and all(isinstance(v, int) and not isinstance(v, bool) for v in tour)):
                raise ValueError("not a list of vertex indices")
            checked = instance.validate(tour)
        except (ValueError, InvalidTourError) as exc:
            return position, f"invalid tour: {str(exc)[:80]}"
        true_cost = instance.tour_cost(checked)
        if not isinstance(cost, (int, float)) or not math.isclose(cost, true_cost, rel_tol=COST_RTOL, abs_tol=1e-12):
            return position, f"cost {str(cost)[:20]} is not the tour's cost {true_cost:.12g}"
        bound = r.get("lower_bound")
        if isinstance(bound, float) and not math.isnan(bound) and bound > true_cost * (1 + 1e-9) + 1e-9:
            return position, f"lower bound {bound:.12g} above the tour's cost {true_cost:.12g}"
        if status == Status.OPTIMAL.value and not (isinstance(bound, float) and bound >= true_cost * (1 - 1e-6) - 1e-9):
            return position, "optimal without a lower bound that meets the cost"
    return None


def _kind_problem(row: dict[str, Any], kinds: dict[str, str | None]) -> str:
    """Why a row's ``solver_kind`` is not one gtspbench writes for its solver, or "" (a missing
    one is filled in after reading; a solver not installed here is judged by the value alone)."""
    kind = row.get("solver_kind")
    if kind is None or (isinstance(kind, float) and math.isnan(kind)):
        return ""
    if kind not in SOLVER_KINDS:
        return f"unknown solver kind {str(kind)[:20]!r} (one of {', '.join(SOLVER_KINDS)})"
    name = str(row["solver_name"])
    if name not in kinds:
        known = registry.kind_of(name)
        kinds[name] = None if known is None else known.value
    if kinds[name] is not None and kind != kinds[name]:
        return f"solver kind {kind!r} is not {name[:40]}'s ({kinds[name]})"
    return ""


def _integer_problem(row: dict[str, Any]) -> str:
    """Why a row's integer columns cannot be stored as they are (SQLite's INTEGER), or ""."""
    low, high = SQLITE_INTEGER
    for column in INTEGER_COLUMNS:
        value = row.get(column)
        if value is None or (isinstance(value, float) and math.isnan(value)):
            if column == "seed":
                return "seed is missing"
            continue
        if isinstance(value, float) and value.is_integer():
            value = int(value)  # a column with gaps is read as floats
        if isinstance(value, bool) or not isinstance(value, int):
            return f"{column} {str(value)[:20]!r} is not an integer"
        if not low <= value <= high or (column != "seed" and value < 0):
            return f"{column} {str(value)[:24]} is out of range ({'-2**63' if column == 'seed' else '0'}..2**63-1)"
    return ""


class _Instances:
    """Each (family, instance) loaded once from its committed file or GTSPLIB."""

    def __init__(self) -> None:
        self._loaded: dict[tuple[str, str], Instance | None] = {}
        self._hashes: dict[int, str] = {}

    def get(self, family: str, name: str) -> Instance | None:
        key = (family, name)
        if key not in self._loaded:
            self._loaded[key] = self._load(family, name)
        return self._loaded[key]

    def hash(self, instance: Instance) -> str:
        if id(instance) not in self._hashes:
            self._hashes[id(instance)] = instance_hash(instance)
        return self._hashes[id(instance)]

    @staticmethod
    def _load(family: str, name: str) -> Instance | None:
        if family == GTSPLIB:
            path = gtsplib_dir() / f"{name}.gtsp"
            return read_gtsplib(path) if name.isprintable() and "/" not in name and path.is_file() else None
        prefix = f"{family}-"
        index = name[len(prefix) :]
        if not name.startswith(prefix) or not index.isdigit() or len(index) != 3:
            return None
        try:
            return datasets.load(family, int(index))
        except (ConfigError, FormatError):
            return None


def _runs(frame: pd.DataFrame) -> set[tuple[str, ...]]:
    return set(frame[list(RUN_COLUMNS)].astype(str).itertuples(index=False, name=None))


def canonical_order(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs oldest first, ties by their key, with ids renumbered 1..N.

    A store's ids record its history (workers finishing out of order, replaced rows), which
    an import does not repeat: a fresh clone's ``import`` then ``export`` wrote the committed
    export's rows in another order and left ``git status`` dirty.  In this order an import
    (which inserts oldest first, ties by id) gives ids that export back to the same bytes."""
    keys = [c for c in ("created_at", *KEY_COLUMNS) if c in runs]
    order = runs[keys].astype(str).where(runs[keys].notna(), "")
    ranked = runs.loc[order.sort_values(keys, kind="stable").index].reset_index(drop=True)
    return ranked.assign(id=range(1, len(ranked) + 1))


def write_export(runs: pd.DataFrame, out: Path, force: bool = False) -> None:
    """Write ``runs`` to ``out`` in :func:`canonical_order`, atomically, refusing to drop runs
    the previous export holds unless ``force``."""
    output_file(out)  # a folder, a file for a folder, a read-only place: one line, first
    if out.exists() and not force:
        try:
            previous = pd.read_csv(out, usecols=list(RUN_COLUMNS), dtype=str, keep_default_na=False)
        except (OSError, ValueError) as exc:
            raise GtspbenchError(
                f"{out}: exists and is not a readable export ({exc}); give --force to replace it"
            ) from None
        lost = _runs(previous) - _runs(runs.fillna(""))
        if lost:
            raise GtspbenchError(
                f"{out}: holds {len(lost)} runs the store lacks; "
                "`gtspbench import` it first, or give --force to replace it"
            )
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, temp = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.parent)
    except OSError as exc:
        raise GtspbenchError(f"{out}: cannot write the export: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            # mtime 0: the same runs give the same bytes, so git sees only real changes
            columns = [c for c in ("id", *ROW_COLUMNS) if c in runs]  # the store's order, whatever the frame's
            canonical_order(runs)[columns].to_csv(fh, index=False, compression={"method": "gzip", "mtime": 0})
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(temp, out)
    except BaseException as exc:
        Path(temp).unlink(missing_ok=True)
        if isinstance(exc, OSError):  # e.g. the disk filled up: the old export is whole
            raise GtspbenchError(f"{out}: cannot write the export: {exc.strerror}") from None
        raise
