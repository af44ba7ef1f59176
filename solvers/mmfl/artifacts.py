"""What ``gtspbench rebuild`` gets from mmfl (entry point ``gtspbench.artifacts``: mmfl), each
part from its own committed inputs: the learning curve (training logs and certified validation
optima) and the latency/throughput table (a recorded timing)."""

from __future__ import annotations

from pathlib import Path

from gtspbench.publish.artifacts import Artifact
from solvers.mmfl import latency, learning_curve


def rebuild_artifacts(root: Path) -> tuple[list[Artifact], list[str]]:
    """Every part's artifacts and notes (a note where a part's inputs are not there)."""
    built: list[Artifact] = []
    notes: list[str] = []
    for part in (learning_curve.artifacts, latency.artifacts):
        more, said = part(root)
        built += more
        notes += said
    return built, notes
