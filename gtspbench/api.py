"""The Python API, for notebooks and scripts: load instances, solve, evaluate a tour, read
the stored runs and the references, with the same guarantees as the command line.

    import gtspbench as gb
    inst = gb.load_instance("n20-m4", 0)
    result = gb.solve(inst, "alns", time_limit=1.0, seed=0)
    gb.evaluate(inst, result.tour) == result.cost      # the core's cost, never the solver's
    gb.runs(study="bench")                             # the committed runs a study counts
    gb.reference(inst)                                 # best stored cost, certified or not

Each function is a thin front to the module that does the work, so there is one path for
each thing: :func:`solve` runs in the isolated worker ``gtspbench solve`` uses
(:mod:`gtspbench.run.single_solve`), :func:`runs` reads the export ``gtspbench rebuild`` reads,
every row checked, and applies the selection rule every table applies.  Modules are imported
inside the functions, so ``import gtspbench`` stays fast (and loads no pandas).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from gtspbench.instance import Instance


@dataclass(frozen=True)
class SolveResult:
    """One solve: the validated tour (0-based vertex indices, from the depot or cluster 0),
    its cost recomputed by the core, wall and CPU seconds (warm-up excluded), the status
    (``ok``, ``timeout``, ``failed``, ``killed``, ...) and why a run failed."""

    instance: str
    solver: str
    budget: str
    status: str
    tour: list[int] | None
    cost: float | None
    wall_s: float
    cpu_s: float
    message: str = ""
    lower_bound: float | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def has_tour(self) -> bool:
        return self.tour is not None


@dataclass(frozen=True)
class Reference:
    """An instance's reference: the best cost any stored run found, ``certified`` when the
    exact solver proved it optimal; ``lower_bound`` is the best proven bound (or None)."""

    family: str
    instance: str
    cost: float
    certified: bool
    solver: str
    lower_bound: float | None


def load_instance(family: str, index: int | str) -> Instance:
    """Instance ``index`` of a family, from its committed file (checked against the dataset
    manifest); for ``gtsplib``, ``index`` is a file's name (``"20kroA100"``) or its position
    in size order."""
    from gtspbench.errors import ConfigError
    from gtspbench.instances.collections import GTSPLIB, load_collection

    is_int = isinstance(index, int) and not isinstance(index, bool)
    if not is_int and (family != GTSPLIB or not isinstance(index, str)):
        raise ConfigError(
            f"load_instance({family!r}, {index!r}): an index is an integer (for gtsplib also a file's name)"
        )
    found = load_collection(family, str(index))
    if len(found) != 1:
        raise ConfigError(
            f"load_instance({family!r}, {index!r}): names {len(found)} instances, not one (load_family selects several)"
        )
    return found[0]


def load_family(name: str, selection: str | None = None) -> list[Instance]:
    """Every instance of a family (or ``gtsplib``); ``selection`` as on the command line
    (``"0-9,12"``, GTSPLIB names)."""
    from gtspbench.instances.collections import load_collection

    return load_collection(name, selection)


def read_gtsplib(path: str | Path) -> Instance:
    """An instance from any GTSPLIB file (malformed: a FormatError naming file and line)."""
    from gtspbench.instances import gtsplib

    return gtsplib.read_gtsplib(path)


def solve(
    instance: Instance,
    solver: str,
    time_limit: float | None = 1.0,
    seed: int = 0,
    work_limit: int | None = None,
    **options: Any,
) -> SolveResult:
    """Solve ``instance`` with ``solver`` (a registry name, ``"lkh:preset=fast"`` or
    ``"module:Class"``; keyword options are added to the spec) in an isolated worker
    process under the harness's hard limit, exactly as ``gtspbench solve`` does, so a crash
    or a hang of the solver is a ``killed`` result, not a dead notebook."""
    from gtspbench.run.execution import Isolation, WorkerProcess
    from gtspbench.run.runner import BudgetSpec, SolverSpec
    from gtspbench.run.single_solve import solve_once

    spec = SolverSpec.parse(solver)
    if options:
        extra = tuple(options.items())
        label = ":".join([spec.label, *(f"{k}={v}" for k, v in extra)])
        spec = SolverSpec(spec.name, spec.options + extra, label)
    budget = BudgetSpec(time_limit=time_limit, work_limit=work_limit)
    with WorkerProcess(Isolation(), "local") as worker:
        bspec, outcome = solve_once(worker, instance, spec, seed, budget)
    sol = outcome.solution
    return SolveResult(
        instance.name,
        spec.label,
        bspec.label,
        sol.status.value,
        sol.tour,
        sol.cost,
        sol.wall_s,
        sol.cpu_s,
        sol.message,
        sol.lower_bound,
        dict(sol.metadata),
    )


def evaluate(instance: Instance, tour: Sequence[int]) -> float:
    """The cost of ``tour`` (0-based vertex indices, read as a cycle) after checking that it
    visits every cluster exactly once; raises :class:`~gtspbench.errors.InvalidTourError`
    naming the first missing or doubled cluster otherwise."""
    return instance.tour_cost(instance.validate(tour))


def runs(study: str | None = None, store: str | Path | None = None) -> pd.DataFrame:
    """The stored runs, one row per run (columns as in :mod:`gtspbench.store`, plus ``ref``,
    ``certified`` and ``gap`` in %): from the committed export ``results/runs.csv.gz``, every
    row checked, or from a store file.  With ``study`` (an embedded config such as
    ``"bench"``, or a YAML file), only the runs that study's tables count, by the rule
    every table uses (:mod:`gtspbench.analysis.selection`), with a ``stale`` column."""
    from gtspbench.analysis.references import references, with_gaps
    from gtspbench.publish.studies import load_study, study_runs

    every = _all_runs(store)
    if study is None:  # every run, not only the current ones
        return with_gaps(every, references(every))
    return study_runs(every, load_study(study))[0]


def reference(instance: Instance, store: str | Path | None = None) -> Reference | None:
    """The reference of ``instance`` among the stored runs (the committed export, or a store
    file) of the same family, name and content; None when no stored run has a tour of it."""
    from gtspbench.analysis.references import references
    from gtspbench.identity.run_key import instance_hash

    every = _all_runs(store)
    mine = every[(every["family"] == instance.family) & (every["instance"] == instance.name)]
    if "instance_hash" in mine:  # an edited instance is not the stored one
        mine = mine[mine["instance_hash"].fillna("").isin(["", instance_hash(instance)])]
    refs = references(mine)
    if refs.empty:
        return None
    row = refs.iloc[0]
    bound = row["lower_bound"]
    return Reference(
        instance.family,
        instance.name,
        float(row["ref"]),
        bool(row["certified"]),
        str(row["ref_solver"]),
        None if math.isnan(bound) else float(bound),
    )


def _all_runs(store: str | Path | None) -> pd.DataFrame:
    if store is not None:
        from gtspbench.store import Store

        with Store(store, readonly=True) as opened:
            return opened.runs()
    from gtspbench.paths import results_dir

    path = (results_dir() / "runs.csv.gz").resolve()
    stat = path.stat() if path.exists() else None
    return _export(path, (stat.st_mtime_ns, stat.st_size) if stat else None).copy()


@functools.lru_cache(maxsize=2)
def _export(path: Path, stamp: tuple[int, int] | None) -> pd.DataFrame:
    """The export, read and checked once per version of the file (about 6 s for 50,000 runs)."""
    from gtspbench.publish.export import read_export

    return read_export(path)
