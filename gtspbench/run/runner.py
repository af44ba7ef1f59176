"""Sweeps: instances x solvers x seeds x budgets, each run validated and stored at once.

The runner never trusts a solver: every solve runs in an isolated worker process
(:mod:`gtspbench.run.execution`) under a hard wall-clock limit, :meth:`gtspbench.solver_api.Solver.solve`
validates each tour and recomputes its cost, and each row is committed as it arrives, so an
interrupted sweep loses at most the runs in progress and a rerun skips everything stored.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm

from gtspbench import registry
from gtspbench.errors import ConfigError
from gtspbench.identity.run_key import SolverIdentity, identity_of, instance_hash
from gtspbench.instance import Instance
from gtspbench.run import jit_notice, stopping
from gtspbench.run.environment import code_version
from gtspbench.run.execution import Isolation, Outcome, Task, make_backend
from gtspbench.run.limits import MAX_COUNT, MAX_SECONDS
from gtspbench.solver_api import Budget, Solver
from gtspbench.store import RunRecord, Store


def _parse_value(text: str) -> Any:
    """Option values on the command line: JSON where it parses (numbers, booleans), else text."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


@dataclass(frozen=True)
class SolverSpec:
    """A solver with options; ``label`` names its row in tables and the store."""

    name: str
    options: tuple[tuple[str, Any], ...] = ()
    label: str = ""
    budget: BudgetSpec | None = None  # overrides the sweep budget (e.g. the exact solver)

    @classmethod
    def parse(cls, text: str) -> SolverSpec:
        """``"lkh"``, ``"lkh:preset=best:runs=3"`` or ``"mypkg.fast:FastGTSP:beam=8"``."""
        name, *opts = text.strip().split(":")
        if opts and "=" not in opts[0] and name not in registry.names() and registry.is_class_spec(f"{name}:{opts[0]}"):
            name = f"{name}:{opts.pop(0)}"
        options = []
        for opt in opts:
            key, eq, value = opt.partition("=")
            if not eq or not key:
                raise ConfigError(f"solver spec {text!r}: options must look like key=value")
            options.append((key, _parse_value(value)))
        return cls(name, tuple(options), text.strip())

    def __post_init__(self) -> None:
        if not self.label:
            object.__setattr__(self, "label", self.name)

    @property
    def options_dict(self) -> dict[str, Any]:
        return dict(self.options)

    def solver_class(self) -> type[Solver]:
        return registry.solver_class(self.name)

    def build(self) -> Solver:
        """The configured solver; raises :class:`ConfigError` for an unknown name or a bad
        option, which is why every sweep builds its solvers before it starts."""
        return self.solver_class()(**self.options_dict)

    def identity(self) -> SolverIdentity:
        """This configured solver's identity now (:mod:`gtspbench.identity.run_key`)."""
        return identity_of(self.name, self.options_dict)

    def config_hash(self) -> str:
        return self.identity().config_hash


@dataclass(frozen=True)
class BudgetSpec:
    """A budget rule: a fixed time limit, or seconds per cluster, and/or a work limit."""

    time_limit: float | None = None
    time_per_cluster: float | None = None
    work_limit: int | None = None

    def __post_init__(self) -> None:
        if self.time_limit is not None and self.time_per_cluster is not None:
            raise ConfigError("give either a time limit or a time per cluster, not both")
        for value in (self.time_limit, self.time_per_cluster):
            if value is not None and not (0 < value <= MAX_SECONDS):
                raise ConfigError(
                    f"budget values must be positive and finite, got {value} (a time limit: at most {MAX_SECONDS:g} s)"
                )
        if self.work_limit is not None and (
            isinstance(self.work_limit, bool)
            or not isinstance(self.work_limit, int)
            or not 0 < self.work_limit <= MAX_COUNT
        ):
            raise ConfigError(
                f"budget values must be positive and finite, got {self.work_limit} "
                f"(a work limit: an integer in 1..{MAX_COUNT})"
            )

    @property
    def label(self) -> str:
        parts = []
        if self.time_limit is not None:
            parts.append(f"t={self.time_limit:g}s")
        if self.time_per_cluster is not None:
            parts.append(f"tpc={self.time_per_cluster:g}s")
        if self.work_limit is not None:
            parts.append(f"w={self.work_limit}")
        return ",".join(parts) or "default"

    def resolve(self, instance: Instance) -> Budget:
        """The concrete budget for one instance (time per cluster counts every cluster)."""
        t = self.time_limit
        if self.time_per_cluster is not None:
            t = round(self.time_per_cluster * instance.m, 6)
        return Budget(t, self.work_limit)


ORDERS = ("solver", "limit", "instance")


@dataclass
class Sweep:
    """What to run: every instance x solver x seed x budget.

    ``order`` is the order of the runs: ``solver`` (each solver's runs together), or
    ``limit`` (every solver at the shortest time limit, then at the next, ...; budgets without
    a fixed time limit last, in the order given), so that a long study stopped part-way has
    whole columns of a time-to-quality table rather than whole solvers, or ``instance``
    (each instance and seed on every solver in turn), so that the machine's drift over a
    timed side-by-side study falls on every solver alike rather than on whichever ran last."""

    instances: list[Instance]
    solvers: list[SolverSpec]
    seeds: list[int] = field(default_factory=lambda: [0])
    budgets: list[BudgetSpec] = field(default_factory=lambda: [BudgetSpec()])
    order: str = "solver"

    def budgets_of(self, spec: SolverSpec) -> list[BudgetSpec]:
        """The budgets ``spec`` runs under: its own, else the sweep's; a solver that takes no
        time limit (its capabilities say so) runs once, without one."""
        budgets = [spec.budget] if spec.budget else self.budgets
        if spec.solver_class().capabilities.time_limited:
            return budgets
        untimed = [BudgetSpec(work_limit=b.work_limit) for b in budgets]
        return list(dict.fromkeys(untimed))

    def tasks(self) -> Iterator[tuple[SolverSpec, Instance, int, BudgetSpec]]:
        """The runs in :attr:`order` (a worker warms each solver up once and keeps it)."""
        pairs = [(spec, budget) for spec in self.solvers for budget in self.budgets_of(spec)]
        if self.order == "limit":  # a stable sort: solvers keep their order within a limit
            pairs.sort(key=lambda pair: math.inf if pair[1].time_limit is None else pair[1].time_limit)
        if self.order == "instance":
            for inst in self.instances:
                for seed in self.seeds:
                    for spec, budget in pairs:
                        yield spec, inst, seed, budget
            return
        for spec, budget in pairs:
            for inst in self.instances:
                for seed in self.seeds:
                    yield spec, inst, seed, budget


def _record(
    spec: SolverSpec,
    identity: SolverIdentity,
    inst: Instance,
    inst_hash: str,
    seed: int,
    bspec: BudgetSpec,
    budget: Budget,
    outcome: Outcome,
    backend: str,
) -> RunRecord:
    cls = spec.solver_class()
    sol = outcome.solution
    return RunRecord(
        family=inst.family,
        instance=inst.name,
        n=inst.n,
        m=inst.m,
        solver=spec.label,
        solver_name=spec.name,
        solver_version=cls.version,
        options=spec.options_dict,
        seed=seed,
        budget=bspec.label,
        time_limit=budget.time_limit,
        work_limit=budget.work_limit,
        config_hash=identity.config_hash,
        tour=sol.tour,
        cost=sol.cost,
        lower_bound=sol.lower_bound,
        status=sol.status.value,
        message=sol.message,
        wall_s=sol.wall_s,
        cpu_s=sol.cpu_s,
        metadata=sol.metadata,
        machine=outcome.machine,
        environment=outcome.environment,
        backend=backend,
        worker=outcome.worker,
        instance_hash=inst_hash,
        files_hash=identity.files,
        solver_kind=cls.kind.value,
    )


@dataclass
class SweepSummary:
    done: int = 0
    skipped: int = 0
    by_status: dict[str, int] = field(default_factory=dict)
    lost: list[str] = field(default_factory=list)  # runs a cluster lost (not stored: rerun)
    stored_elsewhere: int = 0  # runs another sweep stored first (same store, at the same time)

    def count(self, status: str) -> None:
        self.done += 1
        self.by_status[status] = self.by_status.get(status, 0) + 1


Task4 = tuple[SolverSpec, Instance, int, BudgetSpec]


@dataclass
class SweepPlan:
    """A sweep split into the runs a store holds under the current identity and those it
    lacks.  Identities are computed once per sweep: the code hash reads files, and must not
    change mid-sweep."""

    identities: dict[int, SolverIdentity]  # id(spec) ->
    instance_hashes: dict[int, str]  # id(instance) ->
    stored: list[Task4] = field(default_factory=list)
    missing: list[Task4] = field(default_factory=list)


def plan_sweep(sweep: Sweep, store: Store) -> SweepPlan:
    """Which of ``sweep``'s runs ``store`` holds: a stored run counts when its config hash is
    the solver's current one or one proven equivalent (:meth:`SolverIdentity.accepted`) and
    its instance hash is the instance's.  A sweep from a clean tree does not count the rows of
    a dirty one (they are provisional: it replaces them); a sweep from a dirty tree does."""
    identities = {id(spec): spec.identity() for spec in sweep.solvers}
    accepted = {key: ident.accepted() for key, ident in identities.items()}
    hashes = {id(inst): instance_hash(inst) for inst in sweep.instances}
    plan = SweepPlan(identities, hashes)
    stored = store.keys(dirty=code_version().endswith("+dirty"))
    for spec, inst, seed, bspec in sweep.tasks():
        head = (inst.family, inst.name, spec.label, seed, bspec.label)
        if any((*head, config, hashes[id(inst)]) in stored for config in accepted[id(spec)]):
            plan.stored.append((spec, inst, seed, bspec))
        else:
            plan.missing.append((spec, inst, seed, bspec))
    return plan


def run_sweep(
    sweep: Sweep,
    store: Store,
    workers: int = 1,
    progress: bool = True,
    backend: str = "local",
    scheduler: str | None = None,
    isolation: Isolation | None = None,
) -> SweepSummary:
    """Run every task not yet in ``store``, each in an isolated worker process.

    ``backend`` is ``local`` (``workers`` processes here) or ``dask`` (the cluster at
    ``scheduler``, or a LocalCluster of ``workers`` processes).  Each result is committed as
    soon as it arrives; a solver that crashes or overruns its hard limit (see
    :class:`~gtspbench.run.execution.Isolation`) leaves a ``killed`` row and the sweep goes on.
    """
    executor = make_backend(backend, workers, scheduler, isolation)
    for spec in sweep.solvers:
        spec.build()  # fail fast on unknown or unavailable solvers and bad options
    plan = plan_sweep(sweep, store)
    summary = SweepSummary(skipped=len(plan.stored))
    todo: list[tuple[SolverSpec, Instance, int, BudgetSpec, Budget]] = []
    tasks: list[Task] = []
    for spec, inst, seed, bspec in plan.missing:
        budget = bspec.resolve(inst)
        tasks.append(Task(len(todo), spec.solver_class(), spec.options, inst, seed, budget))
        todo.append((spec, inst, seed, bspec, budget))
    bar = tqdm(total=len(todo), disable=not progress, unit="run", dynamic_ncols=True)
    try:  # SIGINT/SIGTERM from here on only stop the backend between results
        with stopping.deferred(), jit_notice.printing(lambda line: tqdm.write(line, file=sys.stderr)):
            for task, outcome, lost in executor.run(tasks):
                spec, inst, seed, bspec, budget = todo[task.key]
                if outcome is None:
                    summary.lost.append(f"{spec.label} {inst.name} seed {seed}: {lost}")
                    status = "lost"
                else:
                    status = outcome.solution.status.value
                    if store.add(
                        _record(
                            spec,
                            plan.identities[id(spec)],
                            inst,
                            plan.instance_hashes[id(inst)],
                            seed,
                            bspec,
                            budget,
                            outcome,
                            executor.name,
                        )
                    ):
                        summary.count(status)
                    else:  # a concurrent sweep stored this identity first: its row, not ours
                        summary.stored_elsewhere += 1
                bar.set_postfix_str(f"{spec.label} {inst.name} {status}", refresh=False)
                bar.update()
    finally:
        bar.close()
    return summary
