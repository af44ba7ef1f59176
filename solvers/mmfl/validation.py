"""The trainer's held-out validation set and its certified optima, shared by training and the
learning curve.

It lives apart from both so that ``train`` (which reports a new model's gap to the optima) and
``learning_curve`` (which certifies the optima and draws the curve) import it and not each
other.  The set of a size is 256 scale-family instances from seed ``VALIDATION_SEED + n``,
drawn apart from the training stream and from the benchmark families; its optima are in
results/mmfl/validation-optima-nN-mM.csv.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np
import torch

from gtspbench.instance import Instance
from gtspbench.instances.distances import cost_matrix
from solvers.mmfl.problem import ProblemBatch, random_scale_batch

RESULTS = Path("results/mmfl")
VALIDATION_SEED = 20_240_601
VALIDATION_SIZE = 256


def parse_size(text: str) -> tuple[int, int]:
    """``n100-m20`` -> (100, 20)."""
    try:
        n, m = text.split("-")
        return int(n.lstrip("n")), int(m.lstrip("m"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size {text!r}: expected nN-mM, e.g. n100-m20") from None


def validation_batch(n: int, m: int, size: int) -> ProblemBatch:
    return random_scale_batch(size, n, m, torch.Generator().manual_seed(VALIDATION_SEED + n))


def validation_instances(n: int, m: int, count: int = VALIDATION_SIZE) -> list[Instance]:
    """The validation set as instances (coordinates exactly as the model sees them)."""
    batch = validation_batch(n, m, count)
    out = []
    for i in range(count):
        xy = batch.coords[i].double().numpy()
        out.append(
            Instance(
                f"val-n{n}-m{m}-{i:03d}",
                batch.labels[i].numpy(),
                cost_matrix(xy, "EXACT_2D"),
                coords=xy,
                depot=0,
                edge_weight_type="EXACT_2D",
                source={"validation": f"n{n}-m{m}", "index": i},
            )
        )
    return out


def optima_path(n: int, m: int, directory: Path = RESULTS) -> Path:
    return directory / f"validation-optima-n{n}-m{m}.csv"


def mean_optimum(n: int, m: int, directory: Path = RESULTS) -> float | None:
    """Mean certified optimum of the validation set, or None unless all are proven."""
    path = optima_path(n, m, directory)
    if not path.exists():
        return None
    rows = list(csv.DictReader(path.open()))
    if len(rows) != VALIDATION_SIZE or any(r["status"] != "optimal" for r in rows):
        return None
    return float(np.mean([float(r["cost"]) for r in rows]))
