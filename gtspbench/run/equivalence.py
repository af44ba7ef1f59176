"""Proving that a change changed no tour: the identity's probe.

``gtspbench identity prove REV`` compares the working tree with commit ``REV``.  For every
solver of the probe whose code hash differs between the two, it runs the same deterministic,
work-limited solves on both trees (:mod:`gtspbench.run.probe_worker`, each tree's own code, one
thread per pool) and compares status, tour and cost of every solve.  Where all are identical it
records the two code hashes as equivalent (:mod:`gtspbench.identity.run_key`), so the runs of the old
code stay current; where any differs it records nothing and says which solve differed.

The probe is the CI regression sweep (``configs/regress.yaml``: one instance of each of the
paper's and the robot families, every deterministic solver under its work limit), by default.
It compares tours, not speed: a change meant to change speed must bump the solver's
``version`` instead, which no equivalence bridges.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gtspbench import registry
from gtspbench.errors import GtspbenchError
from gtspbench.identity.rekey import CommitSource, _git
from gtspbench.identity.run_key import Equivalence, append_equivalences
from gtspbench.paths import REPO_ROOT
from gtspbench.run.config import build_config, embedded_config, load_yaml

PROBE_CONFIG = "regress"
_ONE_THREAD = {k: "1" for k in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")}


@dataclass
class Verdict:
    """One solver's probe: equal on every solve, or the first solve that differed."""

    solver: str
    from_code: str
    to_code: str
    runs: int
    digest: str
    difference: str | None  # None: every solve gave the same tour

    @property
    def equal(self) -> bool:
        return self.difference is None


def probe_tasks(config: str | Path = PROBE_CONFIG) -> dict[str, list[dict[str, Any]]]:
    """solver name -> its probe solves: (instance file, options, seed, work limit)."""
    path = Path(config)
    cfg = build_config(load_yaml(path if path.exists() else embedded_config(str(config))))
    sweep = cfg.sweep
    tasks: dict[str, list[dict[str, Any]]] = {}
    for spec, inst, seed, bspec in sweep.tasks():
        if not spec.solver_class().capabilities.deterministic:
            continue
        file = inst.source.get("file")
        if file is None:
            raise GtspbenchError(f"probe: instance {inst.name} has no file")
        tasks.setdefault(spec.name, []).append(
            {
                "solver": spec.name,
                "options": spec.options_dict,
                "file": str(Path(file).resolve()),
                "seed": seed,
                "work_limit": bspec.work_limit,
            }
        )
    return tasks


def run_probe(tree: Path, tasks: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The results of ``tasks`` solved by the code of ``tree``, in a fresh interpreter."""
    with tempfile.TemporaryDirectory(prefix="gtspbench-probe-") as folder:
        task_file, out_file = Path(folder) / "tasks.json", Path(folder) / "out.json"
        task_file.write_text(json.dumps(tasks))
        worker = Path(__file__).with_name("probe_worker.py")
        env = {**os.environ, **_ONE_THREAD, "PYTHONPATH": str(tree)}
        # -P: the worker's own folder (gtspbench/, whose statistics.py and collections.py
        # would shadow the standard library's) is not put on sys.path
        done = subprocess.run(
            [sys.executable, "-P", str(worker), str(tree), str(task_file), str(out_file)],
            env=env,
            capture_output=True,
            text=True,
            cwd=tree,
        )
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["no message"])[-1]
            raise GtspbenchError(f"probe on {tree}: failed: {last}")
        return json.loads(out_file.read_text())


def _digest(results: list[dict[str, Any]]) -> str:
    return hashlib.sha256(json.dumps(results, sort_keys=True).encode()).hexdigest()[:16]


def prove(
    rev: str,
    solvers: list[str] | None = None,
    config: str | Path = PROBE_CONFIG,
    progress: Callable[[str], None] = lambda _: None,
) -> list[Verdict]:
    """Probe every solver whose code hash differs between ``rev`` and the working tree."""
    try:
        commit = str(_git("rev-parse", "--verify", f"{rev}^{{commit}}"))
    except subprocess.CalledProcessError:
        raise GtspbenchError(f"{rev}: not a commit of this repository") from None
    tasks = probe_tasks(config)
    wanted = solvers or list(tasks)
    unknown = [s for s in wanted if s not in tasks]
    if unknown:
        raise GtspbenchError(f"probe: {', '.join(unknown)} not in the probe ({', '.join(tasks)})")
    verdicts = []
    with tempfile.TemporaryDirectory(prefix="gtspbench-prove-") as folder:
        old = CommitSource(commit, Path(folder))
        for name in wanted:
            cls = registry.solver_class(name)
            before = old.identity(name, tuple(cls.data_files))
            now = cls.code_fingerprint()
            if before is None:
                progress(f"{name}: not a solver at {commit[:12]}")
                continue
            if before[1] == now:
                progress(f"{name}: same code hash {now}: nothing to prove")
                continue
            progress(f"{name}: {before[1]} -> {now}: probing {len(tasks[name])} solves on each tree")
            try:
                old_results = run_probe(old.root, tasks[name])
                new_results = run_probe(REPO_ROOT, tasks[name])
            except GtspbenchError as exc:  # this solver is not proven; the others still may be
                verdicts.append(Verdict(name, before[1], now, 0, "", str(exc)))
                progress(f"{name}: {exc}")
                continue
            difference = None
            for task, a, b in zip(tasks[name], old_results, new_results):
                if a != b:
                    difference = (
                        f"{Path(task['file']).name} seed {task['seed']}: "
                        f"{a['status']} {a['cost']} -> {b['status']} {b['cost']}"
                    )
                    break
            progress(f"{name}: " + ("identical tours" if difference is None else difference))
            verdicts.append(Verdict(name, before[1], now, len(new_results), _digest(new_results), difference))
    return verdicts


def record(verdicts: list[Verdict], rev: str, reason: str) -> int:
    """Write the equal verdicts as equivalences; returns how many were new."""
    commit = str(_git("rev-parse", "--verify", f"{rev}^{{commit}}"))
    head = str(_git("rev-parse", "HEAD"))
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no"))
    to_commit = f"{head[:12]}+changes" if dirty else head[:12]
    return append_equivalences(
        Equivalence(v.solver, v.from_code, v.to_code, v.runs, v.digest, commit[:12], to_commit, reason)
        for v in verdicts
        if v.equal
    )
