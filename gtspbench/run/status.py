"""How far a store is from a study under the current code: ``gtspbench status`` and
``gtspbench run --dry-run``.

Per study and solver label: the runs the study plans, those stored under the current identity
(:func:`gtspbench.run.runner.plan_sweep`), those stored only under an older identity (*stale*:
old code, an older version, or an edited instance), and those never stored, with the time
the stale and missing ones need (:func:`estimate_seconds`).
"""

from __future__ import annotations

import math
import statistics
from dataclasses import asdict, dataclass, field
from typing import Any

from gtspbench.run.runner import Sweep, plan_sweep
from gtspbench.store import Store


@dataclass
class SolverStatus:
    solver: str
    planned: int = 0
    current: int = 0
    stale: int = 0
    missing: int = 0
    estimate_s: float = 0.0
    unknown_time: int = 0  # runs to do with neither a time limit nor a stored time


@dataclass
class StudyStatus:
    study: str
    solvers: list[SolverStatus] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)  # solvers not available here

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @property
    def to_run(self) -> int:
        return sum(s.stale + s.missing for s in self.solvers)


def estimate_seconds(instance: str, n: int, limit: float | None, stored: list[tuple[str, int, float]]) -> float | None:
    """The time a run will take, at most its limit: the median of the stored runs of the same
    solver, budget and instance (a stale run's own time); else the median of the family's,
    each scaled by (n / its n)^2 (LKH's trials and the local searches grow about so: lkh under
    its own rule took 21 s at 400 vertices and 70 s at 783); else the limit; None without
    either."""
    cap = math.inf if limit is None else limit
    own = [wall for name, _, wall in stored if name == instance]
    if own:
        return min(statistics.median(own), cap)
    if stored:
        return min(statistics.median(wall * (n / max(size, 1)) ** 2 for _, size, wall in stored), cap)
    return limit


def study_status(name: str, sweep: Sweep, store: Store) -> StudyStatus:
    plan = plan_sweep(sweep, store)
    heads = {key[:5] for key in store.keys(dirty=True)}  # every stored head, a dirty tree's too
    times = store.wall_times()
    rows: dict[str, SolverStatus] = {}
    for spec, *_ in plan.stored:
        row = rows.setdefault(spec.label, SolverStatus(spec.label))
        row.planned += 1
        row.current += 1
    for spec, inst, seed, bspec in plan.missing:
        row = rows.setdefault(spec.label, SolverStatus(spec.label))
        row.planned += 1
        if (inst.family, inst.name, spec.label, seed, bspec.label) in heads:
            row.stale += 1
        else:
            row.missing += 1
        seconds = estimate_seconds(
            inst.name, inst.n, bspec.resolve(inst).time_limit, times.get((spec.label, inst.family, bspec.label), [])
        )
        if seconds is None:
            row.unknown_time += 1
        else:
            row.estimate_s += seconds
    order = [spec.label for spec in sweep.solvers]
    return StudyStatus(
        name, sorted(rows.values(), key=lambda r: order.index(r.solver) if r.solver in order else len(order))
    )


def committed_status(store: Store) -> list[StudyStatus]:
    """Every study with committed tables (solvers not installed here are left out)."""
    from gtspbench.run.config import build_config, committed_config_names, embedded_config, load_yaml

    out = []
    for name in committed_config_names():
        cfg = build_config(load_yaml(embedded_config(name)))
        status = study_status(name, cfg.sweep, store)
        status.skipped = [line for line in cfg.skip_notices()]
        out.append(status)
    return out


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def plan_lines(studies: list[StudyStatus]) -> list[str]:
    """The plan as a table a person reads (the study column as wide as its longest name)."""
    w = max([16, *(len(study.study) for study in studies)])
    lines = [
        f"{'study':{w}s} {'solver':28s} {'planned':>7s} {'current':>7s} {'stale':>6s} "
        f"{'missing':>7s}  time to run (one worker)"
    ]
    for study in studies:
        for s in study.solvers:
            unknown = f" + {s.unknown_time} of unknown time" if s.unknown_time else ""
            lines.append(
                f"{study.study:{w}s} {s.solver[:28]:28s} {s.planned:7d} {s.current:7d} "
                f"{s.stale:6d} {s.missing:7d}  {_duration(s.estimate_s)}{unknown}"
            )
        total = sum(s.estimate_s for s in study.solvers)
        lines.append(
            f"{study.study:{w}s} {'(all)':28s} {sum(s.planned for s in study.solvers):7d} "
            f"{sum(s.current for s in study.solvers):7d} "
            f"{sum(s.stale for s in study.solvers):6d} "
            f"{sum(s.missing for s in study.solvers):7d}  {_duration(total)}"
        )
        lines.extend(f"{study.study:{w}s} {line}" for line in study.skipped)
    return lines
