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

Budget: the work limit is the number of LKH trials of the main run, RUNS x MAX_TRIALS (RUNS
= min(RUNS, work limit), MAX_TRIALS = work limit // RUNS); each post-optimisation call runs
one run of MAX_TRIALS trials (in a timed run: in a child killed at the deadline, in the time
the main run left, or on the insertion tour when no LKH set-up fits).  The main run is one
LKH call, deterministic per seed without a time limit.  LKH's own TIME_LIMIT is CPU time,
checked only after its ascent, so a time limit is met on the wall clock by
:mod:`solvers.lkh.deadline`: the same call in a child process, killed at the deadline, its
best tour read from the files LKH writes at each improvement.  A timed run uses LKH's own,
cheaper ascent (:mod:`solvers.lkh.parameters`) where it fits, else a cheaper candidate set
started from the insertion tour, chosen from its predicted cost
(:mod:`solvers.lkh.timed_setup`; metadata ``lkh_setup``).
A timed run's first answer is the shared cheapest insertion kernel's tour, cluster-optimised
(within a millisecond), until LKH improves on it; LKH's tour counts only if it was found by
the deadline, so a run ends by its limit with the best tour at it (no tour at all only if even
the insertion tour did not fit: ``timeout``).  The elkai child of the next timed solve is
forked at the end of each one from a process that imported elkai at warm-up
(:class:`PrestartedElkai`), since starting Python and importing elkai takes about 0.1 s, more
than a tight limit, and its CPU would compete with the next solves.  If the deadline cut
LKH off before its tour kept each cluster together, the tour is read from the clusters' first
entries (metadata ``repaired``).  Each new best tour is recorded with its time (metadata
``trajectory``; LKH's own improvements inside the child are not seen one by one).  The
child's CPU is the solve's too, though the zygote, not the worker, forks it: it is passed
on as ``child_cpu_s`` (metadata ``lkh_child_cpu_s``), so that ``cpu_s`` counts it.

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

import queue
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from typing import Any

import numpy as np

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.solver_api import Budget, Capabilities, Solver, SolverOutput
from solvers.anytime import Incumbent
from solvers.kernels import cheapest_insertion_tour, cluster_optimise
from solvers.lkh.backends import ElkaiBackend, ElkaiProcess, make_backend
from solvers.lkh.deadline import DeadlineRun, IsolatedCalls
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
from solvers.lkh.timed_setup import Setup, choose_setup
from solvers.lkh.transform import BrokenTransformedTour, NoonBean
from solvers.rates import RecentRate

_OPTIONS = {"preset", "params", "backend", "executable"}
# Seconds kept back from LKH's deadline for killing it, reading its tour and decoding it: a
# fraction of what is left, at least FINISH_FLOOR_S (the kill and the reads measured 2-5 ms
# at n = 100 on an idle 2-core machine).
FINISH_MARGIN = 0.03
FINISH_FLOOR_S = 0.005
# Seconds per n^2 that the transformation and its problem text take (the median of the last
# few; the warm-up sets it).  Their rate at n = 1,000 was about twice that at n = 200 (memory
# traffic), and sending the text to the child adds a little: SETUP_FACTOR.
_SETUP_RATE = RecentRate(3e-7)
SETUP_FACTOR = 2.0
# Solves of fewer vertices teach no rate: their fixed costs (the child's reply, LKH's start)
# outweigh the n^2 work (at n = 20 the set-up's rate was 13 times that at n = 100).
MIN_RATE_N = 100
# Seconds per n^2 from sending the problem to LKH's first written tour with a child started
# ahead, divided by the set-up's factor (:mod:`solvers.lkh.timed_setup`): it chooses the
# set-up, and a timed run that cannot reach even the cheapest's answers with its insertion
# tour instead of waiting for nothing.  The initial value is a loaded 2-core machine's.
_FIRST_TOUR_RATE = RecentRate(1.5e-6)


class PrestartedElkai:
    """The elkai backend for timed solves, with the child processes of the next solves forked
    ahead from the backend's zygote (:class:`solvers.lkh.backends.ElkaiZygote`), so that
    neither the zygote's start (Python and elkai's import, about 0.1 s) nor a fork falls
    inside a timed solve.

    ``SPARES`` children wait: a solve takes the oldest, and the next one is forked at the end of
    each solve.  While the zygote is still importing elkai, a solve gets a child that would be
    forked on its first call, and a deadline that passes first sends it nothing."""

    name = "elkai"
    SPARES = 2

    def __init__(self, backend: ElkaiBackend):
        self.backend = backend
        self.spares: list[ElkaiProcess] = []
        self.lock = threading.Lock()  # the starter thread fills spares beside the solves
        self.used_spare = False  # whether the last isolated() handed out a child forked ahead
        self.requests: queue.SimpleQueue[None] = queue.SimpleQueue()
        self.starter: threading.Thread | None = None

    def prestart_soon(self) -> None:
        """Ask the starter thread to fill the spares.  One thread that lives as long as the
        process starts the zygote: a child's death signal (PR_SET_PDEATHSIG) fires when the
        *thread* that started it ends, so a short-lived thread would take it along."""
        if self.starter is None:
            self.starter = threading.Thread(target=self._serve, daemon=True)
            self.starter.start()
        self.requests.put(None)

    def _serve(self) -> None:
        while True:
            self.requests.get()
            self.prestart()

    def run(self, *args: Any, **kwargs: Any) -> list[int] | None:
        return self.backend.run(*args, **kwargs)

    def prestart(self) -> None:
        """Fork children until ``SPARES`` are waiting (dead ones are dropped)."""
        zygote = self.backend.zygote()
        with self.lock:
            self.spares = [c for c in self.spares if c.alive()]
            while len(self.spares) < self.SPARES:
                child = ElkaiProcess(zygote)
                child.start()
                self.spares.append(child)

    @contextmanager
    def isolated(self) -> Iterator[ElkaiProcess]:
        with self.lock:
            spare = self.spares.pop(0) if self.spares else None
        self.used_spare = spare is not None and spare.alive()
        # none ready (or it died): forked on its first call
        child = spare if spare is not None and self.used_spare else ElkaiProcess(self.backend.zygote())
        try:
            yield child
        finally:
            if child.requested or not child.alive():
                child.close()
            else:  # never used: still the oldest spare
                with self.lock:
                    self.spares.insert(0, child)


def _gtsp_tour(nb: NoonBean, atsp: list[int]) -> np.ndarray:
    """The GTSP tour of any ATSP tour LKH wrote (the clusters' first entries if broken)."""
    try:
        return nb.decode(np.asarray(atsp))
    except BrokenTransformedTour:
        return nb.first_entries(atsp)


class LKHSolver(Solver):
    """LKH-3 on the Noon-Bean transformation with GLKH's post-optimisation."""

    name = "lkh"
    # 2: cpu_s counts the LKH child (it was the worker's alone); 3: timed runs choose a
    # cheaper candidate set, started from the insertion tour, where the ascent does not fit;
    # 4: timed runs on 500 vertices or more take 20 candidates (parameters.TIMED_LARGE_N)
    version = "4"
    capabilities = Capabilities(asymmetric=True, needs_coordinates=False, needs_depot=False, deterministic=True)

    option_types = None  # its own options and any LKH parameter, checked below

    def __init__(self, **options: Any):
        super().__init__(**options)
        if not isinstance(options.get("params") or {}, dict):
            raise ConfigError("lkh: params must be a mapping of LKH parameters, e.g. {MAX_CANDIDATES: 10}")
        raw = dict(options.get("params") or {})
        for key, value in options.items():
            if key in _OPTIONS:
                continue
            if key.upper() not in USER_KEYWORDS:
                raise ConfigError(f"lkh: unknown option {key!r}; options are {sorted(_OPTIONS)} and LKH parameters")
            raw[key] = value
        self.user_params = user_parameters(raw)
        self.params = preset_parameters(options.get("preset", "default"), self.user_params)
        self.backend = make_backend(options.get("backend", "elkai"), options.get("executable"))
        self.timed_backend = PrestartedElkai(self.backend) if isinstance(self.backend, ElkaiBackend) else self.backend

    def warm_up(self) -> None:
        from gtspbench.instances.families import generate

        super().warm_up()  # compiles the kernels
        self._solve(generate("n20-m4", 0), Budget(time_limit=0.2), 0)  # starts the spare child
        time.sleep(0.3)  # let the spares import elkai
        # set _SETUP_RATE and _FIRST_TOUR_RATE
        self._solve(generate("n100-m20", 0), Budget(time_limit=0.5), 0)
        self._solve(generate("n200-m40", 0), Budget(time_limit=1.0), 0)

    def _first_tour(self, instance: Instance, best: Incumbent) -> np.ndarray:
        """The insertion kernel's tour, cluster-optimised: the answer until LKH beats it."""
        ptr, verts = instance.cluster_csr
        start = (
            int(instance.depot)
            if instance.depot is not None
            else int(instance.clusters[int(np.argmin(instance.cluster_sizes))][0])
        )
        order = instance.cluster_of[cheapest_insertion_tour(start, instance.costs, instance.cluster_of, ptr, verts)]
        tour, cost = cluster_optimise(order, instance.costs, ptr, verts)
        best.offer(tour, cost)
        return tour

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        best = Incumbent(budget)
        drivers: list[IsolatedCalls] = []  # calls in a child, whose CPU the worker cannot see
        try:
            out = self._search(instance, budget, seed, best, drivers)
        except Exception as exc:
            exc.child_cpu_s = sum(d.child_cpu_s for d in drivers)  # type: ignore[attr-defined]  # Solver.solve reads it
            raise
        finally:
            if budget.time_limit is not None and isinstance(self.timed_backend, PrestartedElkai):
                # the next timed solve's children, started beside the return of this one
                self.timed_backend.prestart_soon()
        if drivers:
            out.child_cpu_s = sum(d.child_cpu_s for d in drivers)
            out.metadata["lkh_child_cpu_s"] = round(out.child_cpu_s, 6)
        return out

    def _search(
        self, instance: Instance, budget: Budget, seed: int, best: Incumbent, drivers: list[IsolatedCalls]
    ) -> SolverOutput:
        if instance.m <= 2:  # one cyclic order: cluster optimisation is exact
            ptr, verts = instance.cluster_csr
            tour, cost = cluster_optimise(np.arange(instance.m), instance.costs, ptr, verts)
            best.offer(tour, cost)
            return best.output({"method": "cluster optimisation (m <= 2)"})
        timed = budget.time_limit is not None
        chosen: Setup | None = None
        if timed:
            insertion = self._first_tour(instance, best)
            text = SETUP_FACTOR * _SETUP_RATE.predict(instance.n**2)
            # the finish (killing LKH, reading its files) must fit too, or LKH is only killed
            left = best.left()
            assert left is not None  # timed
            room = left - text - FINISH_FLOOR_S
            chosen = choose_setup(instance.n, room, _FIRST_TOUR_RATE.predict(1.0), self.user_params)
            if chosen is None:  # GLKH's post-optimisation of the insertion tour is all
                trials = int(sized_parameters(self.params, instance.n)["MAX_TRIALS"])
                tour, stats = self._post_optimise(
                    instance, insertion, best, trials, int(self.params["PRECISION"]), seed, drivers
                )
                # "insertion only" marks a construction tour (gtspbench.analysis.run_metadata)
                done = (
                    "post-optimisation only"
                    if stats["kopt_improvements"] + stats["copt_improvements"]
                    else "insertion only"
                )
                return best.output(
                    {
                        "method": f"{done}: no LKH set-up's first tour would come "
                        f"in the {max(room, 0.0):.4f} s left after its problem "
                        f"text ({text:.4f} s predicted) and finish",
                        **stats,
                    }
                )

        setup = time.perf_counter()
        nb = NoonBean.build(instance, int(self.params["PRECISION"]))
        sized = sized_parameters(self.params, instance.n)
        if chosen is not None:
            sized = {**timed_parameters(sized, self.user_params, instance.n), **chosen.params}
        params = {
            **apply_work_limit(sized, budget.work_limit),
            "PRECISION": nb.scaling.precision,
            "SEED": lkh_seed(seed),
        }
        problem = problem_text(nb.matrix, symmetric=False)
        if instance.n >= MIN_RATE_N:
            _SETUP_RATE.observe(time.perf_counter() - setup, instance.n**2)
        metadata: dict[str, Any] = {"backend": self.backend.name, "lkh_params": params, **nb.scaling.metadata()}
        if chosen is None:  # untimed: in-process, deterministic
            atsp = self.backend.run(params, problem, instance.n, None)
            found_at = None
        else:
            metadata["lkh_setup"] = chosen.name
            left = best.left()
            assert left is not None  # timed
            driver = DeadlineRun(
                self.timed_backend,
                params,
                problem,
                instance.n,
                keep_history=True,
                initial_tour=(nb.structured(insertion).tolist() if chosen.initial_tour else None),
            )
            drivers.append(driver)
            sent = time.perf_counter()
            # all of it: keeping 10% or 20% for the post-optimisation did no better at 10 s
            # on 200dsj1000, 201pr1002 and 212u1060 (its LKH calls rarely improved)
            atsp = driver.solve(left - max(FINISH_FLOOR_S, FINISH_MARGIN * left))
            found_at = time.perf_counter()  # LKH's tour was written before this
            metadata.update(driver.stats)
            if driver.history and instance.n >= MIN_RATE_N and getattr(self.timed_backend, "used_spare", False):
                # LKH's first tour, in units of the set-up without ascent
                _FIRST_TOUR_RATE.observe(driver.history[0][0] - sent, chosen.factor * instance.n**2)
            for at, written in driver.history:  # LKH's improvements, when it wrote them
                gtsp = _gtsp_tour(nb, written)
                best.offer(gtsp, instance.tour_cost(gtsp), at=min(at, found_at))
        lkh_s = best.elapsed()
        metadata["lkh_s"] = lkh_s
        if atsp is None:
            return best.output(metadata, "" if best.tour else "LKH recorded no tour before its time limit")
        try:
            tour = nb.decode(np.asarray(atsp))
        except BrokenTransformedTour as exc:
            if not timed:
                raise
            # cut off at its deadline before its tour kept the clusters together
            tour = nb.first_entries(atsp)
            metadata["repaired"] = f"{exc}; read as the clusters' first entries"
        if timed and best.tour is not None and instance.tour_cost(tour) >= best.cost:
            tour = np.asarray(best.tour)  # post-optimise the best so far
        metadata["lkh_cost"] = instance.tour_cost(tour)
        best.offer(tour, metadata["lkh_cost"], at=found_at)

        tour, stats = self._post_optimise(
            instance, tour, best, int(params["MAX_TRIALS"]), nb.scaling.precision, seed, drivers
        )
        metadata.update(stats, post_s=best.elapsed() - lkh_s)
        return best.output(metadata)

    def _post_optimise(
        self,
        instance: Instance,
        tour: np.ndarray,
        best: Incumbent,
        max_trials: int,
        precision: int,
        seed: int,
        drivers: list[IsolatedCalls],
    ) -> tuple[np.ndarray, dict[str, int]]:
        """GLKH's post-optimisation of ``tour``, offered to ``best``; timed, its LKH calls run
        in a child killed at the deadline, the finish kept after them."""
        timed = best.left() is not None

        def post_left() -> float | None:
            left = best.left()
            return None if left is None else left - max(FINISH_FLOOR_S, FINISH_MARGIN * left)

        calls = IsolatedCalls(self.timed_backend)
        if timed:
            drivers.append(calls)
        with calls.isolated() if timed else nullcontext(self.backend) as lkh:
            post = PostOptimiser(instance, lkh, max_trials, precision, lkh_seed(seed), post_left)
            tour = post.run(tour)
        best.offer(tour, instance.tour_cost(tour))
        return tour, post.stats
