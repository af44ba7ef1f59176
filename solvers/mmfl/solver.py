"""Inference solvers ``mmfl``, ``mmfl-nofusion`` and ``pomo``: trained policies, no search.

A run encodes the instance once per augmentation, builds k multi-start rollouts (greedy, or
``samples`` sampled tours per start) and keeps the shortest tour under the instance's own costs.
x8 augmentation re-encodes the 8 dihedral images of the coordinates (distances unchanged).
The model trained at the nearest size (|n - n_trained| smallest) solves every instance; its
name is in the row's metadata.  Instances without a depot: coordinates normalised isotropically
into [0,1]^2, the smallest cluster plays the depot's cluster, one rollout from each of its
vertices.  Explicit-matrix instances are unsupported (the model needs coordinates).

Options: ``mode`` "greedy" (default) | "sample"; ``samples`` per start in sample mode (the work
limit, if given, overrides it: it is the deterministic unit, sampled tours per start and
augmentation); ``starts`` (default int(n/4) with a depot); ``augment`` 8 (default) or 1;
``device`` "auto" (CUDA when present, else CPU) | "cpu" | "cuda"; ``threads`` torch's CPU
threads (default: torch's own, one per core; on a shared machine 1 avoids OpenMP threads
spinning for a core: greedy x8 at n100 took 5 s of wall and 1.9 s of CPU with 2 threads at a
load of 10, against 0.05 s unloaded); ``batch_size`` for :meth:`solve_many`; ``checkpoints``
(a directory of committed weights + cards).
The time limit is not used (``Capabilities.time_limited`` is False, so a sweep runs each
setting once, without one): one pass is the method, and each decode setting (greedy x1, x8,
``samples`` per start x8) is its own point on the time axis, its time everything from the
instance to the tour.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import ClassVar

import numpy as np
import torch

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.solver_api import (
    Budget,
    Capabilities,
    Range,
    Solution,
    Solver,
    SolverKind,
    SolverOutput,
    Status,
    _cpu_seconds,
    checked_solution,
    warm_up_instance,
)
from solvers.mmfl.checkpoints import COMMITTED_DIR, committed_models, load_weights, read_card
from solvers.mmfl.model import MMFLModel
from solvers.mmfl.problem import instances_batch
from solvers.mmfl.rollout import construct


class _PolicySolver(Solver):
    variant: ClassVar[str]
    version = "1"
    capabilities = Capabilities(
        asymmetric=False, needs_coordinates=True, needs_depot=False, deterministic=True, time_limited=False
    )
    kind = SolverKind.NEURAL
    option_types = {
        "device": str,
        "checkpoints": str,
        "batch_size": int,
        "mode": str,
        "samples": int,
        "augment": int,
        "starts": (int, str, type(None)),
        "threads": int,
    }
    # samples x starts x 8 rollouts are decoded at once: a few hundred samples is already
    # a minute per instance on a CPU
    option_ranges = {
        "batch_size": Range(1, 4096),
        "samples": Range(1, 1024),
        "augment": Range(1, 8),
        "starts": Range(1, 10_000),
        "threads": Range(1, 256),
    }

    def __init__(self, **options):
        super().__init__(**options)
        if options.get("mode", "greedy") not in ("greedy", "sample"):
            raise ConfigError(f"{self.name}: mode must be 'greedy' or 'sample', got {options['mode']!r}")
        if options.get("augment", 8) not in (1, 8):
            raise ConfigError(f"{self.name}: augment must be 1 or 8, got {options['augment']!r}")
        self._models: dict[tuple[int, int], MMFLModel] = {}
        self._cards: dict[tuple[int, int], dict] = {}

    # --- set-up ----------------------------------------------------------------------------
    @property
    def device(self) -> torch.device:
        want = self.options.get("device", "auto")
        if want == "auto":
            want = "cuda" if torch.cuda.is_available() else "cpu"
        return torch.device(want)

    def warm_up(self) -> None:
        """Load every trained model of this variant (outside the timing)."""
        if self.options.get("threads"):
            torch.set_num_threads(int(self.options["threads"]))
        directory = Path(self.options.get("checkpoints", COMMITTED_DIR))
        found = committed_models(self.variant, directory)
        if not found:
            raise FileNotFoundError(f"no committed {self.variant} checkpoint in {directory}")
        for size, path in found.items():
            if size not in self._models:
                self._models[size] = load_weights(path, self.device)
                self._cards[size] = read_card(path.with_suffix(".json"))
        self._solve_batch([warm_up_instance()], Budget(), 0)  # first-call set-up, untimed

    def _model_for(self, instance: Instance) -> tuple[int, int]:
        if not self._models:
            self.warm_up()
        n_points = instance.n - 1 if instance.depot is not None else instance.n
        return min(self._models, key=lambda s: (abs(s[0] - n_points), -s[0]))

    # --- solving ---------------------------------------------------------------------------
    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        return self._solve_batch([instance], budget, seed)[0]

    def solve_many(self, instances: list[Instance], budget: Budget = Budget(), seed: int = 0) -> list[Solution]:
        """Solve a dataset in padded batches of ``batch_size`` (default 32) per model; each
        row's wall/cpu time is its share of its batch's (``batch_wall_s`` in metadata)."""
        results: list[Solution | None] = [None] * len(instances)
        todo = []
        for i, inst in enumerate(instances):
            reason = self.unsupported_reason(inst)
            if reason is not None:
                results[i] = Solution(None, None, Status.UNSUPPORTED, 0.0, 0.0, message=reason)
            else:
                todo.append(i)
        groups: dict[tuple[int, int], list[int]] = {}
        for i in todo:
            groups.setdefault(self._model_for(instances[i]), []).append(i)
        size = int(self.options.get("batch_size", 32))
        for idx in groups.values():
            for s in range(0, len(idx), size):
                chunk = idx[s : s + size]
                wall0, cpu0 = time.perf_counter(), _cpu_seconds()
                outs = self._solve_batch([instances[i] for i in chunk], budget, seed)
                wall = (time.perf_counter() - wall0) / len(chunk)
                cpu = (_cpu_seconds() - cpu0) / len(chunk)
                for i, out in zip(chunk, outs):
                    out.metadata["batch_wall_s"] = wall * len(chunk)
                    out.metadata["batch_size"] = len(chunk)
                    results[i] = checked_solution(instances[i], out, wall, cpu)
        return results  # type: ignore[return-value]

    @torch.inference_mode()
    def _solve_batch(self, instances: list[Instance], budget: Budget, seed: int) -> list[SolverOutput]:
        size = self._model_for(instances[0])
        model = self._models[size]
        mode = self.options.get("mode", "greedy")
        if mode not in ("greedy", "sample"):
            raise ValueError(f"mode must be 'greedy' or 'sample', got {mode!r}")
        samples = int(budget.work_limit or self.options.get("samples", 16)) if mode == "sample" else 1
        augment = int(self.options.get("augment", 8))
        if augment not in (1, 8):
            raise ValueError(f"augment must be 1 or 8, got {augment}")
        batch = instances_batch(instances, self.options.get("starts")).repeat_rollouts(samples)
        B, P = batch.prefix.shape[:2]
        big = batch.augmented(augment).to(self.device)
        gen = torch.Generator(device=self.device).manual_seed(seed) if mode == "sample" else None
        out = construct(model, big, sample=mode == "sample", generator=gen)
        # [A*B, P, T] -> [B, A*P, T]: every instance's rollouts under all augmentations
        nodes = out.nodes.cpu().view(augment, B, P, -1).transpose(0, 1).reshape(B, augment * P, -1).numpy()
        valid = np.tile(batch.rollout_mask.numpy(), (1, augment))
        card = self._cards[size]
        meta_base = {
            "model": f"{self.variant}-n{size[0]}-m{size[1]}",
            "model_instances_seen": card.get("instances_seen"),
            "mode": mode,
            "augment": augment,
            "samples_per_start": samples,
            "device": str(self.device),
        }
        outputs = []
        for b, inst in enumerate(instances):
            tours = nodes[b, valid[b], : inst.m]
            costs = inst.costs[tours, np.roll(tours, -1, axis=1)].sum(axis=1)
            best = int(np.argmin(costs))
            meta = dict(meta_base, starts=int(batch.rollout_mask[b].sum()) // samples, rollouts=int(valid[b].sum()))
            outputs.append(SolverOutput(tours[best].tolist(), Status.OK, metadata=meta))
        return outputs


class MMFLSolver(_PolicySolver):
    """MMFL: graph + image encoders with bottleneck fusion."""

    name = "mmfl"
    variant = "mmfl"
    data_files = (r"checkpoints/mmfl-n\d+-m\d+\.(pt|json)",)  # weights and cards, not logs


class MMFLNoFusionSolver(_PolicySolver):
    """MMFL without the fusion module (the paper's 'w/o Multimodal Fusion')."""

    name = "mmfl-nofusion"
    variant = "mmfl-nofusion"
    data_files = (r"checkpoints/mmfl-nofusion-n\d+-m\d+\.(pt|json)",)  # weights and cards, not logs


class POMOSolver(_PolicySolver):
    """Graph encoder only (the paper's POMO row and 'w/o Image Encoder')."""

    name = "pomo"
    variant = "pomo"
    data_files = (r"checkpoints/pomo-n\d+-m\d+\.(pt|json)",)  # weights and cards, not logs
