"""Checkpoints: resume files (weights, optimizer, scheduler, RNG; under results/scratch/) and
committed weights (float16 state dict + JSON card; under solvers/mmfl/checkpoints/).

Committed weights are stored in float16 to halve their size in git; they are loaded back as
float32, and the card's validation length is measured with exactly those rounded weights.
Every checkpoint is read with ``torch.load(weights_only=True)``: tensors, numbers, strings and
plain containers only, so a crafted file cannot run code; a refused or unreadable file is a
:class:`CheckpointError` (one line naming the file).
"""

from __future__ import annotations

import json
import os
import pickle
import platform
import warnings
from pathlib import Path
from typing import Any

import torch

from gtspbench.errors import GtspbenchError
from solvers.mmfl.model import MMFLModel, ModelConfig

COMMITTED_DIR = Path(__file__).resolve().parent / "checkpoints"


def checkpoint_name(variant: str, n: int, m: int) -> str:
    """File stem of a trained model: e.g. ``mmfl-n100-m20``."""
    return f"{variant}-n{n}-m{m}"


def save_resume(path: Path, state: dict[str, Any]) -> None:
    """Write a resume checkpoint atomically (a stop mid-write leaves the old one intact)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)


class CheckpointError(GtspbenchError):
    """A checkpoint file that cannot be read safely (refused global, truncated, not torch)."""


def safe_load(path: Path) -> Any:
    """``torch.load`` restricted to plain data (weights_only=True), errors as one line."""
    try:
        with warnings.catch_warnings():  # torch warns about pickle protocols it may not know
            warnings.simplefilter("ignore", UserWarning)
            return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
        why = next((ln for ln in lines if "GLOBAL" in ln or "Unsupported" in ln), lines[0] if lines else "")
        raise CheckpointError(
            f"{path}: refused: not a plain checkpoint of tensors and containers ({why.rstrip('.')})"
        ) from None
    except Exception as exc:  # the restricted unpickler raises many types on malformed input
        first = (str(exc).strip().splitlines() or [""])[0]
        raise CheckpointError(f"{path}: cannot read checkpoint: {type(exc).__name__} {first}".rstrip()) from None


def load_resume(path: Path) -> dict[str, Any]:
    """A resume checkpoint written by :func:`save_resume` (plain data only)."""
    state = safe_load(path)
    if not isinstance(state, dict) or "model" not in state:
        raise CheckpointError(f"{path}: not a resume checkpoint (no model state)")
    return state


def save_weights(model: MMFLModel, path: Path) -> None:
    """Weights only, float16, with the model config (what is committed)."""
    half = {k: v.detach().to(torch.float16) if v.is_floating_point() else v for k, v in model.state_dict().items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"config": model.cfg.to_dict(), "state_dict": half}, path)


def load_weights(path: Path, device: str | torch.device = "cpu") -> MMFLModel:
    """A model in eval mode, float32, from a committed weights file."""
    blob = safe_load(path)
    if not isinstance(blob, dict) or not {"config", "state_dict"} <= blob.keys():
        raise CheckpointError(f"{path}: not a weights file (needs config and state_dict)")
    model = MMFLModel(ModelConfig(**blob["config"]))
    model.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in blob["state_dict"].items()})
    return model.to(device).eval()


def hardware() -> str:
    """What trained it, in words."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (
        f"CPU {cpu}, {os.cpu_count()} cores shared with other jobs, "
        f"torch {torch.__version__}, {torch.get_num_threads()} thread(s)"
    )


def write_card(path: Path, card: dict[str, Any]) -> None:
    path.write_text(json.dumps(card, indent=2, sort_keys=True) + "\n")


def read_card(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text())


def committed_models(variant: str, directory: Path = COMMITTED_DIR) -> dict[tuple[int, int], Path]:
    """(n, m) -> weights path of every committed model of ``variant``."""
    found = {}
    for card in sorted(directory.glob(f"{variant}-n*-m*.json")):
        info = read_card(card)
        if info.get("variant") == variant:
            found[(int(info["n"]), int(info["m"]))] = card.with_suffix(".pt")
    return found


def size_name(n: int, m: int) -> str:
    return f"n{n}-m{m}"


def training_budget(card: dict[str, Any]) -> dict[str, int]:
    """Training instances per size (``nN-mM`` -> count) of a model, warm-start stages included:
    the card's ``instances_by_size``, or for older cards its own count plus its source's."""
    if "instances_by_size" in card:
        return {k: int(v) for k, v in card["instances_by_size"].items()}
    budget = {size_name(int(card["n"]), int(card["m"])): int(card["instances_seen"])}
    source = card.get("init_from")
    if source:
        earlier = source.get("instances_by_size") or {
            size_name(int(source["n"]), int(source["m"])): int(source["instances_seen"])
        }
        for size, count in earlier.items():
            budget[size] = budget.get(size, 0) + int(count)
    return budget


def training_note(model: str, directory: Path = COMMITTED_DIR) -> dict[str, Any]:
    """What a neural row's model was trained on, for fairness notes in tables: ``model`` is the
    stem in a row's metadata (e.g. ``mmfl-n50-m10``).  Returns trained_size, instances_total,
    instances_by_size and a one-line ``note``; KeyError-free: an unknown model gives a note
    that says so."""
    path = directory / f"{model}.json"
    if not path.exists():
        return {
            "model": model,
            "trained_size": None,
            "instances_total": None,
            "instances_by_size": {},
            "note": f"{model}: no card in {directory}",
        }
    card = read_card(path)
    budget = training_budget(card)
    own = size_name(int(card["n"]), int(card["m"]))
    others = [f"{budget[s]:,} at {s}" for s in budget if s != own]
    note = f"trained at {own} on {budget.get(own, 0):,} instances" + (
        f" (after {' + '.join(others)})" if others else ""
    )
    return {
        "model": model,
        "trained_size": own,
        "instances_total": sum(budget.values()),
        "instances_by_size": budget,
        "note": note,
    }
