"""``gtspbench train``: REINFORCE with POMO's shared baseline for MMFL and its ablations.

Paper settings: Adam lr 1e-4, weight decay 1e-6, cosine annealing (to 1e-6, the authors'
code), gradient-norm clip 1.0, k = int(n/4) rollouts per instance, instances drawn on the fly
from the scale-family rule of the training size.  The loss of a batch is
mean_ij (L_ij - mean_j L_ij) log p(pi_ij) over the k rollouts j of instance i (L = tour length).

A run lives in ``--run-dir``: ``resume.pt`` (weights, optimizer, scheduler, RNG state, counters;
written every ``--save-every`` seconds, at each epoch end and at the stop) and ``log.csv``
(epoch, instances seen, train loss, train length, validation length, lr, wall seconds).
Re-running the same command resumes where it stopped; ``--time-budget`` stops a session after so
many seconds of this invocation.  ``--init-from`` starts a new run from another size's committed
weights (a curriculum; the paper trains each size from scratch), recorded in the card.  On a CPU
with a fixed seed the run is deterministic.
``--export`` writes the committed weights, JSON card and training log of a run and exits.
Each validation also writes a float16 weights snapshot (``snapshots/i{instances}.pt``): the
learning curve (:mod:`solvers.mmfl.learning_curve`) evaluates them against certified optima.

Devices: ``--device cpu|cuda`` picks where the model, the batches and the sampling run (one code
path; instances are drawn on the CPU from the seeded generator, so data do not depend on the
device).  ``--precision auto`` is bf16 autocast on CUDA and float32 on CPU (bf16 autocast was
measured slower on this CPU); ``bf16`` forces autocast on either, ``fp32`` turns it off.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import math
import shutil
import sys
import time
from pathlib import Path

import torch

from gtspbench.errors import GtspbenchError
from solvers.mmfl.checkpoints import (
    COMMITTED_DIR,
    checkpoint_name,
    hardware,
    load_resume,
    load_weights,
    read_card,
    save_resume,
    save_weights,
    size_name,
    training_budget,
    write_card,
)
from solvers.mmfl.model import VARIANTS, MMFLModel, ModelConfig, parameter_count
from solvers.mmfl.problem import random_scale_batch
from solvers.mmfl.rollout import construct
from solvers.mmfl.validation import VALIDATION_SEED, mean_optimum, parse_size, validation_batch


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gtspbench train", description=__doc__.split("\n")[0])
    p.add_argument("--variant", choices=VARIANTS, default="mmfl")
    p.add_argument("--size", type=parse_size, default=(20, 4), help="training size nN-mM")
    p.add_argument("--epochs", type=int, default=200, help="planned epochs (cosine length)")
    p.add_argument("--epoch-size", type=int, default=100_000, help="instances per epoch")
    p.add_argument("--batch-size", type=int, default=128)
    p.add_argument("--lr", type=float, default=1e-4)
    p.add_argument("--lr-min", type=float, default=1e-6)
    p.add_argument("--weight-decay", type=float, default=1e-6)
    p.add_argument("--clip", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--val-size", type=int, default=256)
    p.add_argument("--run-dir", type=Path, default=None, help="default results/scratch/mmfl/VARIANT-nN-mM")
    p.add_argument("--time-budget", type=float, default=None, help="stop after S seconds")
    p.add_argument("--max-batches", type=int, default=None, help="stop after B batches in total")
    p.add_argument("--save-every", type=float, default=300.0, help="seconds between saves")
    p.add_argument(
        "--init-from",
        type=Path,
        default=None,
        help="start a new run from these committed weights (a smaller size's model)",
    )
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--device", default="cpu", help="cpu or cuda (cuda:N)")
    p.add_argument(
        "--precision",
        choices=("auto", "fp32", "bf16"),
        default="auto",
        help="autocast: auto = bf16 on CUDA, fp32 on CPU",
    )
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--export", action="store_true", help="write the run's weights and card to --export-dir and exit")
    p.add_argument("--export-dir", type=Path, default=COMMITTED_DIR)
    return p


@torch.inference_mode()
def validate(model: MMFLModel, batch, device: str, chunk: int = 64) -> float:
    """Mean over the validation set of the best greedy rollout (the multi-start, no augmentation)."""
    model.eval()
    best = []
    for s in range(0, batch.batch_size, chunk):
        part = batch.slice(s, s + chunk).to(device)
        best.append(construct(model, part, sample=False).lengths.min(dim=1).values.cpu())
    model.train()
    return float(torch.cat(best).mean())


def reinforce_loss(lengths: torch.Tensor, log_prob: torch.Tensor) -> torch.Tensor:
    """Shared-baseline REINFORCE loss: mean of (L - mean_j L) * log p over all rollouts."""
    advantage = lengths - lengths.mean(dim=1, keepdim=True)
    return (advantage.detach() * log_prob).mean()


def resolved_precision(device: torch.device | str, precision: str) -> str:
    """``auto`` made concrete: bf16 on CUDA, fp32 elsewhere."""
    if precision == "auto":
        return "bf16" if torch.device(device).type == "cuda" else "fp32"
    return precision


def autocast(device: torch.device | str, precision: str = "fp32"):
    """The mixed-precision context of a step: bf16 autocast or nothing (float32)."""
    device = torch.device(device)
    if resolved_precision(device, precision) == "bf16":
        return torch.autocast(device.type, dtype=torch.bfloat16)
    return contextlib.nullcontext()


def train_step(model, optimizer, batch, generator, clip: float, precision: str = "fp32") -> tuple[float, float]:
    """One policy-gradient step on ``batch``; returns (loss, mean rollout length).  Under bf16
    the network runs in bf16; log-probabilities, lengths and the loss stay float32."""
    with autocast(batch.coords.device, precision):
        out = construct(model, batch, sample=True, generator=generator)
    loss = reinforce_loss(out.lengths, out.log_prob.float())
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(model.parameters(), clip)
    optimizer.step()
    return float(loss.detach()), float(out.lengths.mean().detach())


def make_optimizer(model, args, total_steps: int):
    opt = torch.optim.Adam(model.parameters(), lr=args.lr, weight_decay=args.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=total_steps, eta_min=args.lr_min)
    return opt, sched


def run_dir_of(args) -> Path:
    n, m = args.size
    return args.run_dir or Path("results/scratch/mmfl") / checkpoint_name(args.variant, n, m)


def export(args) -> int:
    """Committed weights (float16) + card from the run's resume checkpoint."""
    n, m = args.size
    run = run_dir_of(args)
    state = load_resume(run / "resume.pt")
    model = MMFLModel(ModelConfig(**state["config"]))
    model.load_state_dict(state["model"])
    stem = checkpoint_name(args.variant, n, m)
    weights = args.export_dir / f"{stem}.pt"
    source = state.get("init_card")
    if source is None:  # runs from before init_card was saved
        source = _init_card(state["args"].get("init_from"))
    budget = {size_name(n, m): int(state["instances_seen"])}
    for size, count in (source or {}).get("instances_by_size", {}).items():
        budget[size] = budget.get(size, 0) + int(count)
    archive_replaced(args.export_dir, stem, budget)
    save_weights(model, weights)
    val = validate(load_weights(weights), validation_batch(n, m, state["args"]["val_size"]), "cpu")
    bpe = state["batches_per_epoch"]
    ref = mean_optimum(n, m) if state["args"]["val_size"] == 256 else None
    card = {
        "variant": args.variant,
        "n": n,
        "m": m,
        "weights": weights.name,
        "parameters": parameter_count(model),
        "instances_seen": state["instances_seen"],
        "batches": state["step"],
        "epochs_completed": round(state["step"] / bpe, 4),
        "epoch_size": state["args"]["epoch_size"],
        "batch_size": state["args"]["batch_size"],
        "planned_epochs": state["args"]["epochs"],
        "lr_now": state["lr"],
        "instances_by_size": budget,
        "wall_time_s": round(state["wall_s"], 1),
        "wall_time_total_s": round(state["wall_s"] + (source or {}).get("wall_time_total_s", 0.0), 1),
        "hardware": state["hardware"],
        "device": state["args"].get("device", "cpu"),
        "precision": resolved_precision(state["args"].get("device", "cpu"), state["args"].get("precision", "fp32")),
        "validation": {
            "instances": state["args"]["val_size"],
            "seed": VALIDATION_SEED + n,
            "rule": "scale family, greedy, best of int(n/4) starts, no augmentation",
            "mean_tour_length": round(val, 5),
            "gap_pct_to_certified_optima": None if ref is None else round(100 * (val / ref - 1), 4),
        },
        "seed": state["args"]["seed"],
        "weights_dtype": "float16",
        "init_from": source,
        "trainer": "solvers.mmfl.train (REINFORCE, shared mean baseline)",
    }
    write_card(args.export_dir / f"{stem}.json", card)
    shutil.copyfile(run / "log.csv", args.export_dir / f"{stem}.log.csv")
    print(f"wrote {weights} (val {val:.4f}, {state['instances_seen']} instances)")
    return 0


def _init_card(path: str | None) -> dict | None:
    """What a warm-started run started from: the source model's card (its own budget)."""
    if not path or path == "None":
        return None
    card = read_card(Path(path).with_suffix(".json"))
    earlier = (card.get("init_from") or {}).get(
        "wall_time_total_s", (card.get("init_from") or {}).get("wall_time_s", 0.0)
    )
    total_wall = card.get("wall_time_total_s", card["wall_time_s"] + earlier)
    return {
        "weights": Path(path).name,
        "n": card["n"],
        "m": card["m"],
        "instances_seen": card["instances_seen"],
        "wall_time_s": card["wall_time_s"],
        "instances_by_size": training_budget(card),
        "wall_time_total_s": round(total_wall, 1),
        "validation_mean_tour_length": card.get("validation", {}).get("mean_tour_length"),
    }


def archive_replaced(directory: Path, stem: str, new_budget: dict[str, int]) -> None:
    """Keep the card and training log of a model that an export replaces, under history/
    (the learning curve reads them; the weights themselves are not kept).  Exporting the same
    run again (same instances per size) replaces nothing."""
    card = directory / f"{stem}.json"
    if not card.exists():
        return
    old = training_budget(read_card(card))
    if old == new_budget:
        return
    total = sum(old.values())
    hist = directory / "history"
    hist.mkdir(exist_ok=True)
    for suffix in (".json", ".log.csv"):
        src = directory / f"{stem}{suffix}"
        dst = hist / f"{stem}-i{total}{suffix}"
        if src.exists() and not dst.exists():
            shutil.copyfile(src, dst)


def main(argv: list[str]) -> int:
    """Parse, train or export; a bad device or checkpoint is one line on stderr, exit 2."""
    args = build_parser().parse_args(argv)
    torch.set_num_threads(args.threads)
    try:
        check_device(args.device)
        return export(args) if args.export else train(args)
    except GtspbenchError as exc:
        print(f"gtspbench train: error: {exc}", file=sys.stderr)
        return 2


def check_device(device: str) -> None:
    try:
        dev = torch.device(device)
    except RuntimeError as exc:
        raise GtspbenchError(f"--device {device!r}: {exc}") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise GtspbenchError(f"--device {device}: CUDA is not available on this machine")
    if dev.type not in ("cpu", "cuda"):
        raise GtspbenchError(f"--device {device}: only cpu and cuda are supported")


def sampling_generator(device: str, data_gen: torch.Generator, seed: int) -> torch.Generator:
    """The generator of the rollouts' sampling: on CPU the data generator itself (one stream,
    as before); on CUDA a generator on the device (multinomial needs one there)."""
    if torch.device(device).type == "cpu":
        return data_gen
    return torch.Generator(device=device).manual_seed(seed + 1)


def train(args) -> int:
    n, m = args.size
    run = run_dir_of(args)
    batches_per_epoch = max(1, args.epoch_size // args.batch_size)
    total = args.epochs * batches_per_epoch
    torch.manual_seed(args.seed)
    model = MMFLModel(ModelConfig(variant=args.variant)).to(args.device)
    opt, sched = make_optimizer(model, args, total)
    gen = torch.Generator().manual_seed(args.seed)
    sample_gen = sampling_generator(args.device, gen, args.seed)
    state = {"step": 0, "instances_seen": 0, "wall_s": 0.0}
    init_card = None  # the source model's card as it was when this run started
    resume = run / "resume.pt"
    if resume.exists():
        saved = load_resume(resume)
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["optimizer"])
        sched.load_state_dict(saved["scheduler"])
        gen.set_state(saved["generator"])
        if sample_gen is not gen and "sample_generator" in saved:
            sample_gen.set_state(saved["sample_generator"])
        state = {k: saved[k] for k in state}
        init_card = saved.get("init_card")
        print(f"resumed {resume} at batch {state['step']} ({state['instances_seen']} instances)")
    elif args.init_from is not None:
        model.load_state_dict(load_weights(args.init_from).state_dict())
        init_card = _init_card(str(args.init_from))
    val_batch = validation_batch(n, m, args.val_size)
    log_path = run / "log.csv"
    run.mkdir(parents=True, exist_ok=True)
    if not log_path.exists():
        with log_path.open("w", newline="") as fh:
            csv.writer(fh).writerow(
                ["epoch", "batch", "instances_seen", "train_loss", "train_len", "val_len", "lr", "wall_s"]
            )
        v0 = validate(model, val_batch, args.device)
        _log(log_path, 0, 0, 0, math.nan, math.nan, v0, sched.get_last_lr()[0], 0.0)
        save_weights(model, run / "snapshots" / f"i{state['instances_seen']}.pt")

    def save() -> None:
        save_resume(
            resume,
            {
                "model": model.state_dict(),
                "optimizer": opt.state_dict(),
                "scheduler": sched.state_dict(),
                "generator": gen.get_state(),
                **({} if sample_gen is gen else {"sample_generator": sample_gen.get_state()}),
                "config": model.cfg.to_dict(),
                "args": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
                "batches_per_epoch": batches_per_epoch,
                "lr": sched.get_last_lr()[0],
                "hardware": hardware(),
                "init_card": init_card,
                **state,
            },
        )

    t_start = time.perf_counter()
    last_save = t_start
    wall0 = state["wall_s"]
    losses, lens = [], []
    from tqdm import tqdm

    bar = tqdm(
        total=total,
        initial=state["step"],
        disable=args.no_progress,
        unit="batch",
        desc=checkpoint_name(args.variant, n, m),
        mininterval=5.0,
    )
    limit = total if args.max_batches is None else min(total, args.max_batches)
    stop = False
    while state["step"] < limit and not stop:
        batch = random_scale_batch(args.batch_size, n, m, gen).to(args.device)
        loss, length = train_step(model, opt, batch, sample_gen, args.clip, args.precision)
        sched.step()
        losses.append(loss)
        lens.append(length)
        state["step"] += 1
        state["instances_seen"] += args.batch_size
        now = time.perf_counter()
        state["wall_s"] = wall0 + now - t_start
        bar.update(1)
        bar.set_postfix(len=f"{length:.3f}")
        stop = (args.time_budget is not None and now - t_start >= args.time_budget) or state["step"] >= limit
        if state["step"] % batches_per_epoch == 0 or stop:
            epoch = state["step"] / batches_per_epoch
            v = validate(model, val_batch, args.device)
            _log(
                log_path,
                round(epoch, 4),
                state["step"],
                state["instances_seen"],
                sum(losses) / len(losses),
                sum(lens) / len(lens),
                v,
                sched.get_last_lr()[0],
                state["wall_s"],
            )
            losses, lens = [], []
            save_weights(model, run / "snapshots" / f"i{state['instances_seen']}.pt")
            save()
            last_save = time.perf_counter()
        elif now - last_save >= args.save_every:
            save()
            last_save = time.perf_counter()
    bar.close()
    return 0


def _log(path: Path, *row) -> None:
    with path.open("a", newline="") as fh:
        csv.writer(fh).writerow([f"{x:.6g}" if isinstance(x, float) else x for x in row])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
