"""Tours made elsewhere, scored as runs (``gtspbench evaluate``): a program that cannot run
under the harness (a GPU model, a paper's released tours) still gets rows in the tables, with
every tour validated and costed by the core like any solver's, and its times marked as what
they are: declared, not measured.

File formats (JSON Lines: one JSON object per line; blank lines are skipped):

- **tours**: ``{"instance": "n20-m4-000", "tour": [1, 7, 12, 15, 20]}`` per line.
  ``instance`` is the instance's name (for a family also its index, ``0``..``29``; for
  ``gtsplib`` the file's name without ``.gtsp``); ``tour`` lists **1-based** vertex ids, the
  node ids of the instance's GTSPLIB file, one vertex per cluster, read as a cycle;
  optional ``seed`` (an integer >= 0, default 0) when the file holds several runs of an
  instance.  Each (instance, seed) once.
- **times** (optional): either one ``{"instance": ..., "seconds": 0.12}`` per tour (``seed``
  as in the tours file), or a single line ``{"batch_total_s": 3.5, "batch_size": 30}``: the
  total seconds for all the file's tours, solved in batches of ``batch_size``, spread evenly
  over the tours.  The seconds are recorded as the run's wall and CPU time.

A malformed file (not JSON, a wrong key or type, an unknown instance, a tour twice, a time
missing) is refused with one line naming the file and line, and nothing is stored.  A
well-formed tour that is not a valid GTSP tour (a vertex id out of range, a cluster missing
or visited twice) is stored as a ``failed`` run with the reason.

The runs have solver name :data:`EXTERNAL`, the given label as their row, budget
:data:`BUDGET`, and an identity (config hash) made of the hashes of the two files' contents:
re-evaluating a changed file gives new rows, the same file again gives none.  How their
times were obtained is recorded in the ``environment`` JSON (:mod:`gtspbench.run.declared_times`),
which is what makes the tables mark them.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import re
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gtspbench import registry
from gtspbench.errors import ConfigError, FormatError
from gtspbench.identity.run_key import config_hash, instance_hash
from gtspbench.instance import Instance
from gtspbench.instances import datasets
from gtspbench.instances.collections import GTSPLIB, gtsplib_files
from gtspbench.instances.families import ALL_FAMILIES
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.run.declared_times import BATCH_SPREAD, NOT_GIVEN, PER_INSTANCE, TIMING_KEY
from gtspbench.run.environment import software_versions
from gtspbench.run.limits import MAX_SECONDS
from gtspbench.solver_api import Solution, SolverKind, SolverOutput, Status, checked_solution
from gtspbench.store import RunRecord, Store

EXTERNAL = SolverKind.EXTERNAL.value  # the solver name of every such run (no registry solver has it), and its kind
VERSION = "1"  # of this file format and scoring
BUDGET = "external"  # the budget label: the harness set no limit
MACHINE = {"host": EXTERNAL, "cpu": "not recorded: tours made elsewhere"}
MAX_FILE_BYTES = 256 << 20
MAX_LABEL_CHARS = 100
TOUR_KEYS = {"instance", "tour", "seed"}
TIME_KEYS = {"instance", "seconds", "seed"}
BATCH_KEYS = {"batch_total_s", "batch_size"}
_LABEL = re.compile(r"^[\w.+\-:=@/]+$")


@dataclass(frozen=True)
class GivenTour:
    """One line of a tours file: vertex ids as given (1-based)."""

    line: int
    instance: str
    seed: int
    ids: tuple[int, ...]


@dataclass(frozen=True)
class GivenTimes:
    """Declared seconds per (instance, seed), and how they were declared."""

    timing: str
    seconds: dict[tuple[str, int], float]
    batch_total_s: float | None = None
    batch_size: int | None = None


@dataclass
class Evaluation:
    """What ``gtspbench evaluate`` did: per status counts, new rows, the first failure."""

    label: str
    family: str
    tours: int
    instances: int  # of the family's, how many have a tour in the file
    family_size: int
    new: int
    by_status: Counter[str]
    timing: str
    first_failure: str = ""

    def line(self, tours_path: Path, store_path: Path) -> str:
        statuses = ", ".join(f"{k} {v}" for k, v in sorted(self.by_status.items()))
        failure = f"; first failure: {self.first_failure}" if self.first_failure else ""
        return (
            f"{self.label} on {self.family}: {self.tours} tours of {self.instances} of "
            f"{self.family_size} instances from {tours_path} "
            f"({statuses}; times {self.timing}); {self.new} runs new, "
            f"{self.tours - self.new} already stored; store {store_path}{failure}"
        )


# --- reading -------------------------------------------------------------------------------
def read_bytes(path: Path) -> bytes:
    """A file's bytes, read once (parsed and hashed from the same bytes), at most
    :data:`MAX_FILE_BYTES`."""
    try:
        with path.open("rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise FormatError(str(path), None, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise FormatError(str(path), None, f"larger than {MAX_FILE_BYTES >> 20} MiB")
    return data


def _json_lines(path: Path, data: bytes) -> Iterator[tuple[int, dict[str, Any]]]:
    """(line number, object) of each non-blank line; anything else is one FormatError."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(
            str(path), data[: exc.start].count(b"\n") + 1, f"not UTF-8 text: byte 0x{data[exc.start]:02x}"
        ) from None
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            value = json.loads(line)
        except (json.JSONDecodeError, RecursionError) as exc:
            message = exc.msg if isinstance(exc, json.JSONDecodeError) else "nested too deeply"
            raise FormatError(str(path), number, f"not JSON ({message})") from None
        if not isinstance(value, dict):
            raise FormatError(
                str(path), number, 'expected a JSON object such as {"instance": "n20-m4-000", "tour": [1, 2, 3]}'
            )
        yield number, value


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _keys(path: Path, line: int, obj: dict[str, Any], allowed: set[str], required: set[str]) -> None:
    unknown = sorted(set(obj) - allowed)
    if unknown:
        raise FormatError(str(path), line, f"unknown key {unknown[0][:40]!r}; keys: " + ", ".join(sorted(allowed)))
    missing = sorted(required - set(obj))
    if missing:
        raise FormatError(str(path), line, f"missing key {missing[0]!r}")


def _seed(path: Path, line: int, obj: dict[str, Any]) -> int:
    seed = obj.get("seed", 0)
    if not _is_int(seed) or not 0 <= seed < 2**63:
        raise FormatError(str(path), line, f"seed {str(seed)[:20]} is not an integer >= 0")
    return seed


class FamilyInstances:
    """The instances of one family (or GTSPLIB) by name, each loaded when first named."""

    def __init__(self, family: str):
        if family not in (*ALL_FAMILIES, GTSPLIB):
            raise ConfigError(f"unknown family {family!r}; known: {', '.join(ALL_FAMILIES)}, {GTSPLIB}")
        self.family = family
        self._loaders: dict[str, Callable[[], Instance]]
        if family == GTSPLIB:
            self._loaders = {p.stem: functools.partial(read_gtsplib, p) for p in gtsplib_files()}
        else:
            self._loaders = {
                f"{family}-{i:03d}": functools.partial(datasets.load, family, i)
                for i in range(datasets.INSTANCES_PER_FAMILY)
            }
        self._loaded: dict[str, Instance] = {}

    def name_of(self, given: Any) -> str | None:
        """The instance name that ``given`` (a name, or a family's index) means, or None."""
        if _is_int(given) and self.family != GTSPLIB:
            given = f"{self.family}-{given:03d}" if 0 <= given < 1000 else None
        return given if isinstance(given, str) and given in self._loaders else None

    def get(self, name: str) -> Instance:
        if name not in self._loaded:
            self._loaded[name] = self._loaders[name]()
        return self._loaded[name]

    def __len__(self) -> int:
        return len(self._loaders)


def read_tours(path: Path, data: bytes, instances: FamilyInstances) -> list[GivenTour]:
    """The tours of a tours file (see the module docstring); malformed: one FormatError."""
    tours: list[GivenTour] = []
    first_line: dict[tuple[str, int], int] = {}
    for line, obj in _json_lines(path, data):
        _keys(path, line, obj, TOUR_KEYS, {"instance", "tour"})
        name = instances.name_of(obj["instance"])
        if name is None:
            raise FormatError(str(path), line, f"unknown instance {str(obj['instance'])[:40]!r} of {instances.family}")
        ids = obj["tour"]
        if not isinstance(ids, list) or not all(_is_int(v) for v in ids):
            raise FormatError(str(path), line, "tour must be a list of integer vertex ids (1-based, as in GTSPLIB)")
        seed = _seed(path, line, obj)
        if (name, seed) in first_line:
            raise FormatError(
                str(path), line, f"{name} seed {seed} is given twice (first on line {first_line[(name, seed)]})"
            )
        first_line[(name, seed)] = line
        tours.append(GivenTour(line, name, seed, tuple(ids)))
    if not tours:
        raise FormatError(str(path), None, "no tours (expected one JSON object per line)")
    return tours


def _seconds(path: Path, line: int, key: str, value: Any) -> float:
    if (
        not isinstance(value, (int, float))
        or isinstance(value, bool)
        or not (math.isfinite(value) and 0 <= value <= MAX_SECONDS)
    ):
        raise FormatError(str(path), line, f"{key} {str(value)[:20]} is not a number of seconds in 0..{MAX_SECONDS:g}")
    return float(value)


def read_times(path: Path | None, data: bytes, tours: list[GivenTour], instances: FamilyInstances) -> GivenTimes:
    """The declared times of ``tours`` (see the module docstring); no path: not given."""
    if path is None:
        return GivenTimes(NOT_GIVEN, {})
    lines = list(_json_lines(path, data))
    if lines and BATCH_KEYS & set(lines[0][1]):
        line, obj = lines[0]
        _keys(path, line, obj, BATCH_KEYS, BATCH_KEYS)
        if len(lines) > 1:
            raise FormatError(str(path), lines[1][0], "a batch total is the file's only line")
        total = _seconds(path, line, "batch_total_s", obj["batch_total_s"])
        size = obj["batch_size"]
        if not _is_int(size) or size < 1:
            raise FormatError(str(path), line, f"batch_size {str(size)[:20]} is not an integer >= 1")
        each = total / len(tours)
        return GivenTimes(BATCH_SPREAD, {(t.instance, t.seed): each for t in tours}, total, size)
    wanted = {(t.instance, t.seed) for t in tours}
    seconds: dict[tuple[str, int], float] = {}
    for line, obj in lines:
        _keys(path, line, obj, TIME_KEYS, {"instance", "seconds"})
        name = instances.name_of(obj["instance"])
        key = (name or "", _seed(path, line, obj))
        if key not in wanted:
            raise FormatError(
                str(path), line, f"{str(obj['instance'])[:40]!r} seed {key[1]} has no tour in the tours file"
            )
        if key in seconds:
            raise FormatError(str(path), line, f"{key[0]} seed {key[1]} is given twice")
        seconds[key] = _seconds(path, line, "seconds", obj["seconds"])
    missing = [t for t in tours if (t.instance, t.seed) not in seconds]
    if missing:
        raise FormatError(
            str(path),
            None,
            f"no time for {missing[0].instance} seed "
            f"{missing[0].seed} (tours file line {missing[0].line}); give every "
            "tour a time, or one batch total",
        )
    return GivenTimes(PER_INSTANCE, seconds)


def check_label(label: str) -> str:
    """A row label for tables: plain text, and not a registry solver's name (its rows are the
    harness's measurements, never to be confused with declared ones)."""
    label = label.strip()
    if not label or len(label) > MAX_LABEL_CHARS or not _LABEL.match(label):
        raise ConfigError(f"label {label[:40]!r}: 1 to {MAX_LABEL_CHARS} letters, digits or ._+-:=@/ characters")
    if label.partition(":")[0] in (*registry.names(), EXTERNAL):
        raise ConfigError(f"label {label!r} names a gtspbench solver; choose another for tours made elsewhere")
    return label


# --- scoring -------------------------------------------------------------------------------
def score(instance: Instance, ids: tuple[int, ...], seconds: float) -> Solution:
    """A given tour as a run's solution: validated and costed by the core
    (:func:`gtspbench.solver_api.checked_solution`, as for every solver)."""
    out_of_range = [v for v in ids if not 1 <= v <= instance.n]
    if out_of_range:
        out = SolverOutput(
            None,
            Status.FAILED,
            message=(
                f"invalid tour: vertex id {out_of_range[0]} is not in 1..{instance.n} (ids are 1-based, as in GTSPLIB)"
            ),
        )
    else:
        out = SolverOutput([v - 1 for v in ids])
    return checked_solution(instance, out, seconds, seconds)


@dataclass(frozen=True)
class Submission:
    """Both files read and checked whole, before anything is stored."""

    label: str
    instances: FamilyInstances
    tours: list[GivenTour]
    times: GivenTimes
    tours_file: str
    times_file: str | None
    options: dict[str, str | None]  # the files' content hashes: the runs' identity


def read_submission(family: str, tours_path: Path, label: str, times_path: Path | None = None) -> Submission:
    """The checked tours and times of ``family``; a malformed file raises one FormatError,
    a bad label or family one ConfigError."""
    label = check_label(label)
    instances = FamilyInstances(family)
    tours_data = read_bytes(tours_path)
    times_data = b"" if times_path is None else read_bytes(times_path)
    tours = read_tours(tours_path, tours_data, instances)
    times = read_times(times_path, times_data, tours, instances)
    options = {
        "tours_sha256": hashlib.sha256(tours_data).hexdigest(),
        "times_sha256": None if times_path is None else hashlib.sha256(times_data).hexdigest(),
    }
    return Submission(
        label, instances, tours, times, tours_path.name, None if times_path is None else times_path.name, options
    )


def record_submission(sub: Submission, store: Store) -> Evaluation:
    """One run per tour, each validated and costed; identities already stored are skipped,
    so the same files twice add nothing."""
    identity = config_hash(EXTERNAL, VERSION, "", sub.options)
    times = sub.times
    environment: dict[str, Any] = {"versions": software_versions(), TIMING_KEY: times.timing}
    if times.batch_size is not None:
        environment.update(batch_total_s=times.batch_total_s, batch_size=times.batch_size)
    result = Evaluation(
        sub.label,
        sub.instances.family,
        len(sub.tours),
        len({t.instance for t in sub.tours}),
        len(sub.instances),
        0,
        Counter(),
        times.timing,
    )
    for given in sub.tours:
        inst = sub.instances.get(given.instance)
        sol = score(inst, given.ids, times.seconds.get((given.instance, given.seed), math.nan))
        result.by_status[sol.status.value] += 1
        if sol.status is Status.FAILED and not result.first_failure:
            result.first_failure = f"{given.instance} (line {given.line}): {sol.message}"
        record = RunRecord(
            family=inst.family,
            instance=inst.name,
            n=inst.n,
            m=inst.m,
            solver=sub.label,
            solver_name=EXTERNAL,
            solver_version=VERSION,
            options=sub.options,
            seed=given.seed,
            budget=BUDGET,
            time_limit=None,
            work_limit=None,
            config_hash=identity,
            tour=sol.tour,
            cost=sol.cost,
            lower_bound=None,
            status=sol.status.value,
            message=sol.message,
            wall_s=sol.wall_s,
            cpu_s=sol.cpu_s,
            metadata={"tours_file": sub.tours_file, "times_file": sub.times_file, "line": given.line},
            machine=MACHINE,
            environment=environment,
            backend=EXTERNAL,
            worker="",
            instance_hash=instance_hash(inst),
            files_hash=str(sub.options["tours_sha256"])[:12],
            solver_kind=EXTERNAL,
        )
        result.new += store.add(record)
    return result
