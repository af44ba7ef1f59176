"""``lkh``: LKH-3 on the Noon-Bean ATSP of the GTSP, then GLKH's post-optimisation.

This is GLKH's method (Helsgaun 2015) run on LKH-3 as elkai ships it (which has no GTSP
type): transform (:mod:`solvers.lkh.transform`), solve the ATSP with LKH, read the GTSP tour
off the vertices through which the clusters are entered, and alternate LKH on the chosen
vertices with cluster optimisation while it improves (:mod:`solvers.lkh.post_optimise`).

Options (keyword arguments, or ``lkh:key=value`` on the command line):

- ``preset``: ``fast``, ``default`` or ``best`` (:data:`solvers.lkh.parameters.PRESETS`);
- ``params``: a mapping of raw LKH parameters, e.g. ``{"MAX_CANDIDATES": 10}``; any LKH
  parameter may also be given directly as an option in lower case (``runs=3``);
- ``backend``: ``elkai`` (default, in-process) or ``executable`` with ``executable=PATH``
  (or $LKH_EXECUTABLE, or ``LKH`` on the PATH).

Budget: the work limit is the number of LKH trials of the main run, RUNS x MAX_TRIALS
(RUNS = min(RUNS, work limit), MAX_TRIALS = work limit // RUNS); each post-optimisation
call runs one run of MAX_TRIALS trials.  The main run is one LKH call, deterministic per
seed without a time limit.  LKH's own TIME_LIMIT is CPU time, checked only after its ascent,
so a time limit is met on the wall clock by :mod:`solvers.lkh.deadline`: the same call in a
child process, killed at the deadline, its best tour read from the files LKH writes at each
improvement.  A timed run uses LKH's own, cheaper ascent (:mod:`solvers.lkh.parameters`).
A run with no tour by its deadline (its ascent and first trial did not fit) is a
``timeout`` without a tour; if the deadline cut LKH off before its tour kept each cluster
together, the tour is read from the clusters' first entries (metadata ``repaired``).

Precision: LKH works on integers, and elkai's LKH reads them exactly only below 2^24.  Any m
arcs must cost less than ``M = 2^23 - 1`` (:mod:`solvers.lkh.transform`), so integral costs
are passed exactly when ``m * max cost < M`` (every GTSPLIB instance up to 200 vertices);
otherwise every arc is rounded to within ``0.5 / scale``, a relative precision of about
``0.5 m / M`` of the largest arc (2.4e-6 for m = 40); metadata records ``scale``,
``arc_error`` and ``relative_arc_error``.  The final tour's cost is recomputed in float64 by
the harness, and its vertices are re-chosen exactly (in float) by cluster optimisation.

Licence: LKH (and so elkai) is free for academic and non-commercial use only.
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.solver_api import Budget, Capabilities, Solver, SolverOutput, Status
from solvers.kernels import cluster_optimise
from solvers.lkh.backends import make_backend
from solvers.lkh.deadline import DeadlineRun
from solvers.lkh.lkh_text import problem_text
from solvers.lkh.parameters import (
    USER_KEYWORDS,
    apply_work_limit,
    lkh_seed,
    preset_parameters,
    sized_parameters,
    timed_parameters,
    user_parameters,
)
from solvers.lkh.post_optimise import PostOptimiser
from solvers.lkh.transform import BrokenTransformedTour, NoonBean

_OPTIONS = {"preset", "params", "backend", "executable"}


class LKHSolver(Solver):
    """LKH-3 on the Noon-Bean transformation with GLKH's post-optimisation."""

    name = "lkh"
    version = "1"
    capabilities = Capabilities(asymmetric=True, needs_coordinates=False, needs_depot=False,
                                deterministic=True)

    option_types = None  # its own options and any LKH parameter, checked below

    def __init__(self, **options: Any):
        super().__init__(**options)
        raw = dict(options.get("params") or {})
        for key, value in options.items():
            if key in _OPTIONS:
                continue
            if key.upper() not in USER_KEYWORDS:
                raise ConfigError(f"lkh: unknown option {key!r}; options are {sorted(_OPTIONS)} "
                                  "and LKH parameters")
            raw[key] = value
        self.user_params = user_parameters(raw)
        self.params = preset_parameters(options.get("preset", "default"), self.user_params)
        self.backend = make_backend(options.get("backend", "elkai"), options.get("executable"))

    def warm_up(self) -> None:
        from gtspbench.families import generate

        self._solve(generate("n20-m4", 0), Budget(work_limit=10), 0)

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        start = time.perf_counter()

        def time_left() -> float | None:
            if budget.time_limit is None:
                return None
            return budget.time_limit - (time.perf_counter() - start)

        if instance.m <= 2:  # one cyclic order: cluster optimisation is exact
            ptr, verts = instance.cluster_csr
            tour, _ = cluster_optimise(np.arange(instance.m), instance.costs, ptr, verts)
            return SolverOutput(tour, Status.OK,
                                metadata={"method": "cluster optimisation (m <= 2)"})

        nb = NoonBean.build(instance, int(self.params["PRECISION"]))
        sized = sized_parameters(self.params, instance.n)
        if budget.time_limit is not None:
            sized = timed_parameters(sized, self.user_params)
        params = {**apply_work_limit(sized, budget.work_limit),
                  "PRECISION": nb.scaling.precision, "SEED": lkh_seed(seed)}
        problem = problem_text(nb.matrix, symmetric=False)
        metadata: dict[str, Any] = {"backend": self.backend.name, "lkh_params": params,
                                    **nb.scaling.metadata()}
        if budget.time_limit is None:
            atsp = self.backend.run(params, problem, instance.n, None)
        else:
            driver = DeadlineRun(self.backend, params, problem, instance.n)
            atsp = driver.solve(time_left())
            metadata.update(driver.stats)
        lkh_s = time.perf_counter() - start
        metadata["lkh_s"] = lkh_s
        if atsp is None:
            return SolverOutput(None, Status.TIMEOUT, metadata=metadata,
                                message="LKH recorded no tour before its time limit")
        try:
            tour = nb.decode(np.asarray(atsp))
        except BrokenTransformedTour as exc:
            if budget.time_limit is None:
                raise
            # cut off at its deadline before its tour kept the clusters together
            tour = nb.first_entries(atsp)
            metadata["repaired"] = f"{exc}; read as the clusters' first entries"
        metadata["lkh_cost"] = instance.tour_cost(tour)
        post = PostOptimiser(instance, self.backend, int(params["MAX_TRIALS"]),
                             nb.scaling.precision, lkh_seed(seed), time_left)
        tour = post.run(tour)
        metadata.update(post.stats, post_s=time.perf_counter() - start - lkh_s)
        return SolverOutput(tour, Status.OK, metadata=metadata)
