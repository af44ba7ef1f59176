"""The solver protocol: one ``solve(instance, budget, seed) -> Solution`` for every solver.

A subclass implements :meth:`Solver._solve` and returns a :class:`SolverOutput` with its tour;
:meth:`Solver.solve` times it (wall and CPU), turns exceptions into ``failed`` rows, and
validates the tour and recomputes its cost with the core's :class:`~gtspbench.instance.Instance`,
so that no solver's own cost claim reaches the store.  The built-in solvers live in the
``solvers`` package; the core finds every solver through :mod:`gtspbench.registry` only.
"""

from __future__ import annotations

import hashlib
import inspect
import math
import os
import re
import time
import traceback
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar

import numpy as np

from gtspbench import fingerprint as _fingerprint
from gtspbench.errors import ConfigError, InvalidTourError
from gtspbench.instance import Instance


class Status(str, Enum):
    """How a run ended.  Only ``ok``, ``optimal``, ``feasible`` and ``timeout`` rows carry a tour."""

    OK = "ok"  # a valid tour
    OPTIMAL = "optimal"  # a valid tour proven optimal (lower bound meets it)
    FEASIBLE = "feasible"  # a valid tour with a lower bound that does not meet it
    TIMEOUT = "timeout"  # the time limit ended the run; a tour if it had one
    FAILED = "failed"  # the solver raised or returned an invalid tour
    UNSUPPORTED = "unsupported"  # the solver cannot take this kind of instance
    KILLED = "killed"  # the harness killed the worker (hard limit, crash, memory)
    HARNESS = "harness"  # the harness could not run it (not the solver's fault): a rerun retries it

    @property
    def has_tour(self) -> bool:
        return self in (Status.OK, Status.OPTIMAL, Status.FEASIBLE, Status.TIMEOUT)


class SolverKind(str, Enum):
    """What kind of solver made a run: how the tables read its time (stored with each run)."""

    ANYTIME = "anytime"  # searches until its limit and returns its best tour so far
    NEURAL = "neural"  # a learned model's fixed decoding: no time limit, one pass
    EXACT = "exact"  # proves optimality (or a lower bound) within its limit
    EXTERNAL = "external"  # tours made by a program outside the harness (a command, a file)


@dataclass(frozen=True)
class Budget:
    """What a solver may spend: a wall-clock limit and/or a deterministic work limit.

    ``work_limit`` is counted in the solver's own unit (iterations, trials, generations,
    solutions; each solver documents it) so that tests and the CI regression never depend on
    the clock.  A solver with neither limit uses its own default stopping rule.
    """

    time_limit: float | None = None
    work_limit: int | None = None

    @property
    def label(self) -> str:
        parts = []
        if self.time_limit is not None:
            parts.append(f"t={self.time_limit:g}s")
        if self.work_limit is not None:
            parts.append(f"w={self.work_limit}")
        return ",".join(parts) or "default"


@dataclass(frozen=True)
class Capabilities:
    """What a solver can take; the runner records ``unsupported`` instead of calling it."""

    asymmetric: bool = True  # accepts asymmetric cost matrices
    needs_coordinates: bool = False  # needs 2-D coordinates (neural solvers)
    needs_depot: bool = False  # needs a depot vertex in a cluster of its own
    deterministic: bool = True  # same seed and work limit give the same tour on a CPU
    time_limited: bool = True  # honours Budget.time_limit (False: one fixed pass; a sweep
    # runs it once, with the time limit left out of its budget)


@dataclass
class SolverOutput:
    """What :meth:`Solver._solve` returns: a tour (vertex indices, cyclic) and what it knows."""

    tour: Sequence[int] | np.ndarray | None
    status: Status = Status.OK
    lower_bound: float | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    message: str = ""
    # CPU seconds of processes the worker did not fork and wait for itself (e.g. LKH's child,
    # forked by a zygote): neither os.times() nor RUSAGE_CHILDREN sees them
    child_cpu_s: float = 0.0


@dataclass
class Solution:
    """A validated run: ``cost`` is recomputed by the core, never the solver's claim."""

    tour: list[int] | None
    cost: float | None
    status: Status
    wall_s: float
    cpu_s: float
    lower_bound: float | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    message: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "cost": self.cost,
            "tour": self.tour,
            "status": self.status.value,
            "wall_s": self.wall_s,
            "cpu_s": self.cpu_s,
            "lower_bound": self.lower_bound,
            "metadata": self.metadata,
            "message": self.message,
        }


def _cpu_seconds() -> float:
    """CPU time of this process, its threads and its finished children (LKH executables)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


_CONTROL_CHARACTERS = re.compile(r"[\x00-\x1f\x7f]")


def check_option_value(solver: str, key: str, value: Any) -> None:
    """Option values are plain data (text, numbers, booleans, lists and mappings of them) and
    text holds no control characters, so no value can smuggle a line into a solver's parameter
    file or a command line."""
    if isinstance(value, str):
        if _CONTROL_CHARACTERS.search(value):
            raise ConfigError(f"{solver}: option {key}={value!r} holds a control character")
    elif isinstance(value, float):
        if not math.isfinite(value):
            raise ConfigError(f"{solver}: option {key}={value!r} is not a finite number")
    elif isinstance(value, (list, tuple)):
        for item in value:
            check_option_value(solver, key, item)
    elif isinstance(value, dict):
        for k, item in value.items():
            check_option_value(solver, key, str(k))
            check_option_value(solver, f"{key}.{k}", item)
    elif not (value is None or isinstance(value, (bool, int))):
        raise ConfigError(f"{solver}: option {key} must be text, a number or a boolean, not {type(value).__name__}")


def check_option_type(solver: str, key: str, value: Any, types: Mapping[str, type | tuple[type, ...]]) -> None:
    """``value`` of option ``key`` has one of the types that ``types`` gives it."""
    if key not in types:
        known = ", ".join(sorted(types)) or "none"
        raise ConfigError(f"{solver}: unknown option {key!r}; options: {known}")
    declared = types[key]
    allowed = declared if isinstance(declared, tuple) else (declared,)
    if float in allowed:
        allowed = allowed + (int,)
    if isinstance(value, bool) and bool not in allowed:
        allowed = ()
    if not isinstance(value, allowed):
        names = " or ".join(t.__name__ for t in allowed if t is not int or float not in allowed)
        raise ConfigError(f"{solver}: option {key}={value!r} must be {names or 'not a boolean'}")


MAX_SEED = 2**63 - 1  # SQLite's INTEGER: a seed must fit in a row


@dataclass(frozen=True)
class Range:
    """The closed interval a numeric option (or a seed) may take, declared beside the option
    so that a value the solver cannot survive (an LKH array of 2^31 entries, a division by a
    zero count) is one line when the spec is parsed, never a crashed or stalled worker.
    Integer bounds make an integer range: its message says "an integer".  ``or_zero``
    admits 0 too, for a count whose 0 means "the default" (LKH's ``KICK_TYPE``)."""

    low: int | float
    high: int | float
    or_zero: bool = False

    @property
    def integral(self) -> bool:
        return isinstance(self.low, int) and isinstance(self.high, int)

    def __str__(self) -> str:
        kind = "an integer" if self.integral else "a number"
        return f"{'0 or ' if self.or_zero else ''}{kind} in [{self.low}, {self.high}]"

    def check(self, solver: str, key: str, value: Any) -> None:
        """Refuse a number outside the range; other types are :func:`check_option_type`'s."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return
        if not (self.low <= value <= self.high or (self.or_zero and value == 0)):
            raise ConfigError(f"{solver}: {key} must be {self}, got {value!r}")


def check_option_ranges(solver: str, options: Mapping[str, Any], ranges: Mapping[str, Range]) -> None:
    """Every option that ``ranges`` names lies in its range."""
    for key, value in options.items():
        if key in ranges:
            ranges[key].check(solver, key, value)


WARM_UP_WORK_LIMIT = 10  # in each solver's own unit: enough to run every kernel once

# the warm-up instance: a depot (vertex 0) and 4 clusters of 2 points in the unit square
_WARM_UP_COORDS = [
    [0.5, 0.5],
    [0.1, 0.1], [0.2, 0.3],
    [0.9, 0.1], [0.8, 0.3],
    [0.9, 0.9], [0.7, 0.8],
    [0.1, 0.9], [0.3, 0.7],
]  # fmt: skip
_WARM_UP_CLUSTERS = [0, 1, 1, 2, 2, 3, 3, 4, 4]


def warm_up_instance(integral: bool = False, asymmetric: bool = False) -> Instance:
    """The fixed tiny instance a warm-up solves, built here so that no warm-up depends on a
    generator.  ``asymmetric`` scales the upper triangle (a solver's directed kernels);
    ``integral`` rounds 100 x the costs (the int32 kernels of integral costs)."""
    coords = np.array(_WARM_UP_COORDS)
    costs = np.linalg.norm(coords[:, None, :] - coords[None, :, :], axis=2)
    if asymmetric:
        costs[np.triu_indices_from(costs, 1)] *= 1.5
    if integral:
        costs = np.rint(100 * costs)
    kind = "-".join(["warm-up"] + ["asym"] * asymmetric + ["int"] * integral)
    return Instance(kind, np.array(_WARM_UP_CLUSTERS), costs, coords=coords, depot=0)


class Solver(ABC):
    """Base class of every solver.  Subclasses set ``name``, ``version``, ``capabilities``
    (and ``kind`` when not an anytime search) and implement :meth:`_solve`; options are keyword
    arguments of the constructor.

    ``option_types`` maps each option a solver takes to the type(s) its value may have (``float``
    admits integers); None: the subclass checks its options itself in its constructor.
    ``option_ranges`` gives each numeric option its :class:`Range`.  The
    constructor must reject a bad option with a :class:`ConfigError` and stay cheap: the
    harness builds every solver of a sweep before the sweep starts, so a bad spec is one line
    at parse time, never a stored failure.
    """

    name: ClassVar[str]
    version: ClassVar[str] = "1"
    capabilities: ClassVar[Capabilities] = Capabilities()
    kind: ClassVar[SolverKind] = SolverKind.ANYTIME
    option_types: ClassVar[Mapping[str, type | tuple[type, ...]] | None] = {}
    # the range of each numeric option (checked by the constructor, beside the types)
    option_ranges: ClassVar[Mapping[str, Range]] = {}
    # the seeds the solver's generator takes (PyVRP's is 32-bit); checked when a sweep or a
    # solve is parsed (:meth:`check_seed`)
    seed_range: ClassVar[Range] = Range(0, MAX_SEED)
    # regular expressions of the files beside the solver's module that decide its tours
    # (model weights), relative to that module's folder: part of the code hash
    data_files: ClassVar[tuple[str, ...]] = ()

    def __init__(self, **options: Any):
        for key, value in options.items():
            check_option_value(self.name, key, value)
        if self.option_types is not None:
            for key, value in options.items():
                check_option_type(self.name, key, value, self.option_types)
        check_option_ranges(self.name, options, self.option_ranges)
        self.options = options

    @classmethod
    def check_seed(cls, seed: int) -> None:
        """Refuse a seed outside :attr:`seed_range`, naming the solver and the range."""
        cls.seed_range.check(cls.name, "seed", seed)

    def unsupported_reason(self, instance: Instance) -> str | None:
        """Why this solver cannot take ``instance``, or None."""
        caps = self.capabilities
        if not caps.asymmetric and not instance.is_symmetric:
            return "asymmetric costs are not supported"
        if caps.needs_coordinates and instance.coords is None:
            return "needs 2-D coordinates; the instance has an explicit matrix"
        if caps.needs_depot and instance.depot is None:
            return "needs a depot"
        return None

    def warm_up(self) -> None:
        """Compile kernels / load models before any timed solve (never timed nor stored).
        Default: one solve of :func:`warm_up_instance` under a small work limit, which compiles
        (or loads from numba's cache) the kernels a solve calls; its tour is thrown away."""
        self._solve(warm_up_instance(), Budget(work_limit=WARM_UP_WORK_LIMIT), 0)

    @classmethod
    def code_fingerprint(cls) -> str:
        """Hash of the normalized source a solve of this class executes and of its
        :attr:`data_files` (:mod:`gtspbench.fingerprint`): part of a run's identity."""
        return cls._hash_code(_fingerprint.code_hash)

    @classmethod
    def files_fingerprint(cls) -> str:
        """The same files' full bytes: provenance only, never identity."""
        return cls._hash_code(_fingerprint.files_hash)

    @classmethod
    def _hash_code(cls, how: Any) -> str:
        try:
            inspect.getfile(cls)
        except (TypeError, OSError):  # defined interactively: nothing to hash but its name
            return hashlib.sha256(cls.__qualname__.encode()).hexdigest()[:12]
        tree = _fingerprint.SourceTree.current(cls.__module__)
        return str(how(tree, cls.__module__, cls.data_files))

    def fingerprint(self) -> str:
        """The code fingerprint of this configured solver; a solver whose behaviour lives in
        files outside Python (an external program) adds their hash."""
        return self.code_fingerprint()

    @abstractmethod
    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        """Solve ``instance`` within ``budget``; deterministic given ``seed`` and a work limit."""

    def solve(self, instance: Instance, budget: Budget, seed: int = 0) -> Solution:
        """Run the solver, time it, and validate its tour.  Never raises for solver faults."""
        reason = self.unsupported_reason(instance)
        if reason is not None:
            return Solution(None, None, Status.UNSUPPORTED, 0.0, 0.0, message=reason)
        wall0, cpu0 = time.perf_counter(), _cpu_seconds()
        try:
            out = self._solve(instance, budget, seed)
        except Exception as exc:  # a solver fault is a result, not a crash of the sweep
            wall, cpu = time.perf_counter() - wall0, _cpu_seconds() - cpu0
            cpu += float(getattr(exc, "child_cpu_s", 0.0))  # a solver may attach it on the way out
            tb = traceback.extract_tb(exc.__traceback__)[-1]
            where = f" at {os.path.basename(tb.filename)}:{tb.lineno}" if tb else ""
            return Solution(None, None, Status.FAILED, wall, cpu, message=f"{type(exc).__name__}: {exc}{where}")
        wall, cpu = time.perf_counter() - wall0, _cpu_seconds() - cpu0
        return checked_solution(instance, out, wall, cpu + out.child_cpu_s)


def checked_solution(instance: Instance, out: SolverOutput, wall_s: float, cpu_s: float) -> Solution:
    """Turn a solver's output into a :class:`Solution`: validate the tour, recompute its cost.

    An invalid tour becomes a ``failed`` run whose message says which cluster is wrong.
    """
    status = Status(out.status)
    if out.tour is None or not status.has_tour:
        if status.has_tour and status is not Status.TIMEOUT:
            return Solution(
                None,
                None,
                Status.FAILED,
                wall_s,
                cpu_s,
                out.lower_bound,
                out.metadata,
                out.message or "solver returned no tour",
            )
        return Solution(None, None, status, wall_s, cpu_s, out.lower_bound, out.metadata, out.message)
    try:
        tour = instance.canonical(instance.validate(out.tour))
    except InvalidTourError as exc:
        return Solution(None, None, Status.FAILED, wall_s, cpu_s, out.lower_bound, out.metadata, f"invalid tour: {exc}")
    cost = instance.tour_cost(tour)
    if out.lower_bound is not None and out.lower_bound > cost * (1 + 1e-9) + 1e-9:
        return Solution(
            None,
            None,
            Status.FAILED,
            wall_s,
            cpu_s,
            out.lower_bound,
            out.metadata,
            f"lower bound {out.lower_bound} exceeds the tour's cost {cost}",
        )
    return Solution([int(v) for v in tour], cost, status, wall_s, cpu_s, out.lower_bound, out.metadata, out.message)
