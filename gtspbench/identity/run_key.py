"""A run's identity: everything that determines its result, and nothing else.

A stored run is keyed by (family, instance, solver label, seed, budget, config hash,
instance hash).  The *config hash* covers the solver's name, the version it declares, its
options and its *code hash* (:mod:`gtspbench.fingerprint`: the normalized source of the
modules a solve executes, and the solver's data files); the *instance hash* covers the
instance's content (costs, clusters, depot, coordinates), so an edited instance never reuses
a run of the old one.

Two rules keep the identity honest in both directions:

- a change that changes tours changes the code hash, which retires the rows it affects;
- a change meant to change speed bumps the solver's ``version`` (time-limited rows depend on
  speed), and a refactor that changes no tour -- a move, a rename -- is recorded as an
  *equivalence* of two code hashes in :data:`EQUIVALENCES`, proven by ``gtspbench identity
  prove REV``, which reruns a deterministic work-limited probe on both trees
  (:mod:`gtspbench.run.equivalence`).  Runs of an equivalent code hash stay current.

The full bytes of the same files (``files_hash``) and the commit are kept as provenance
columns; they never decide reuse.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gtspbench import registry
from gtspbench.errors import FormatError, GtspbenchError
from gtspbench.instance import Instance
from gtspbench.paths import results_dir
from gtspbench.store import decoded

EQUIVALENCE_FIELDS = [
    "solver",
    "from_code",
    "to_code",
    "probe_runs",
    "probe_digest",
    "from_commit",
    "to_commit",
    "reason",
]


def equivalences_path() -> Path:
    return results_dir() / "identity" / "equivalences.csv"


def config_hash(name: str, version: str, code: str, options: dict[str, Any]) -> str:
    """The 12-hex-digit hash of a configured solver (see the module docstring)."""
    blob = json.dumps([name, str(version), code, options], sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def instance_hash(instance: Instance) -> str:
    """A 16-hex-digit hash of what a solver sees of ``instance``: costs, clusters, depot and
    coordinates (not its name or the file's formatting)."""
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(instance.costs, dtype="<f8").tobytes())
    digest.update(np.ascontiguousarray(instance.cluster_of, dtype="<i8").tobytes())
    digest.update(f"depot={instance.depot}".encode())
    if instance.coords is not None:
        digest.update(np.ascontiguousarray(instance.coords, dtype="<f8").tobytes())
    return digest.hexdigest()[:16]


@dataclass(frozen=True)
class Equivalence:
    """Two code hashes of one solver that gave the same tours on a probe."""

    solver: str
    from_code: str
    to_code: str
    probe_runs: int
    probe_digest: str
    from_commit: str
    to_commit: str
    reason: str


def read_equivalences(path: Path | None = None) -> list[Equivalence]:
    path = path or equivalences_path()
    if not path.exists():
        return []
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames != EQUIVALENCE_FIELDS:
            raise FormatError(str(path), 1, f"expected the columns {', '.join(EQUIVALENCE_FIELDS)}")
        out = []
        for line, row in enumerate(reader, start=2):
            try:
                # the columns are checked above; probe_runs is the one that is not text
                out.append(Equivalence(**{**row, "probe_runs": int(row["probe_runs"])}))  # type: ignore[arg-type]
            except (TypeError, ValueError):
                raise FormatError(str(path), line, "not an equivalence row") from None
        return out


def append_equivalences(rows: Iterable[Equivalence], path: Path | None = None) -> int:
    """Record equivalences (not already recorded); returns how many were new."""
    path = path or equivalences_path()
    known = {(e.solver, e.from_code, e.to_code) for e in read_equivalences(path)}
    new = [r for r in rows if (r.solver, r.from_code, r.to_code) not in known and r.from_code != r.to_code]
    if not new:
        return 0
    path.parent.mkdir(parents=True, exist_ok=True)
    fresh = not path.exists()
    with path.open("a", newline="") as fh:
        writer = csv.DictWriter(fh, EQUIVALENCE_FIELDS, lineterminator="\n")
        if fresh:
            writer.writeheader()
        for row in new:
            writer.writerow(row.__dict__)
    _classes.cache_clear()
    return len(new)


@functools.lru_cache(maxsize=8)
def _classes(path: Path) -> dict[tuple[str, str], frozenset[str]]:
    """(solver, code hash) -> its equivalence class (transitive, both directions)."""
    links: dict[tuple[str, str], set[str]] = {}
    for e in read_equivalences(path):
        links.setdefault((e.solver, e.from_code), set()).add(e.to_code)
        links.setdefault((e.solver, e.to_code), set()).add(e.from_code)
    classes: dict[tuple[str, str], frozenset[str]] = {}
    for solver, code in links:
        if (solver, code) in classes:
            continue
        group, todo = set(), [code]
        while todo:
            c = todo.pop()
            if c not in group:
                group.add(c)
                todo.extend(links.get((solver, c), ()))
        for c in group:
            classes[(solver, c)] = frozenset(group)
    return classes


def equivalent_codes(solver: str, code: str, path: Path | None = None) -> frozenset[str]:
    """Every code hash of ``solver`` recorded as equivalent to ``code`` (itself included)."""
    return _classes((path or equivalences_path()).resolve()).get((solver, code), frozenset({code}))


@dataclass(frozen=True)
class SolverIdentity:
    """A configured solver's identity now: its config hash and those it accepts as its own."""

    name: str
    version: str
    code: str
    files: str
    options_json: str

    @property
    def options(self) -> dict[str, Any]:
        return json.loads(self.options_json)

    @property
    def config_hash(self) -> str:
        return config_hash(self.name, self.version, self.code, self.options)

    def accepted(self, path: Path | None = None) -> frozenset[str]:
        """The config hashes whose runs count as this configuration's: the code hashes
        proven equivalent, with the same name, version and options."""
        return frozenset(
            config_hash(self.name, self.version, c, self.options) for c in equivalent_codes(self.name, self.code, path)
        )


def identity_of(name: str, options: dict[str, Any]) -> SolverIdentity:
    """The identity of solver ``name`` with ``options`` under the code here and now (building
    the solver checks its options: a :class:`ConfigError` for a bad one)."""
    solver = registry.solver_class(name)(**options)
    cls = type(solver)
    return SolverIdentity(
        name,
        str(cls.version),
        solver.fingerprint(),
        cls.files_fingerprint(),
        json.dumps(options, sort_keys=True, default=str),
    )


@functools.cache
def accepted_now(name: str, options_json: str) -> frozenset[str] | None:
    """The config hashes current for a stored (solver name, options JSON), or None when the
    solver cannot be built here (not installed): its rows cannot be judged."""
    try:
        options = decoded(options_json) if options_json else {}
        return identity_of(name, options).accepted()
    except (GtspbenchError, ValueError, TypeError, OSError):
        return None
