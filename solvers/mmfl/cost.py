"""What the paper's training schedule costs: FLOPs per training instance, counted by torch's
``FlopCounterMode`` on one real training step (sampled rollouts, loss, backward) at each size,
and GPU-hours for 20M instances (200 epochs x 100,000) at an assumed sustained rate.

The count covers matrix products, attention and the patch convolution (what dominates); the
rate is an assumption, not a measurement: a d = 128 model with a step-by-step decoder keeps an
H100 far below its 989 dense bf16 TFLOP/s (small kernels, launch-bound decoding), so three
assumed rates bracket the estimate; calibrate one epoch on a device to replace them.

    python -m solvers.mmfl.cost
"""

from __future__ import annotations

import argparse
import sys

import torch
from torch.utils.flop_counter import FlopCounterMode

from solvers.mmfl.model import VARIANTS, MMFLModel, ModelConfig
from solvers.mmfl.problem import random_scale_batch
from solvers.mmfl.train import train_step

PAPER_INSTANCES = 20_000_000
SIZES = ((20, 4), (50, 10), (100, 20), (150, 30), (200, 40))
RATES_TFLOPS = (10.0, 30.0, 100.0)  # assumed sustained rates on one H100 (low to high)


def flops_per_instance(variant: str, n: int, m: int, batch: int = 4) -> float:
    """Counted FLOPs of one training step divided by its instances (seeded, CPU)."""
    torch.manual_seed(0)
    model = MMFLModel(ModelConfig(variant=variant))
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    gen = torch.Generator().manual_seed(0)
    data = random_scale_batch(batch, n, m, gen)
    with FlopCounterMode(display=False) as counter:
        train_step(model, opt, data, gen, 1.0)
    return counter.get_total_flops() / batch


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--instances", type=int, default=PAPER_INSTANCES)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    print(
        "variant,size,gflops_per_instance,pflops_total," + ",".join(f"h100_hours_at_{r:g}_tflops" for r in RATES_TFLOPS)
    )
    total = dict.fromkeys(RATES_TFLOPS, 0.0)
    for variant in args.variants.split(","):
        for n, m in SIZES:
            f = flops_per_instance(variant, n, m)
            hours = [f * args.instances / (r * 1e12) / 3600 for r in RATES_TFLOPS]
            for r, h in zip(RATES_TFLOPS, hours):
                total[r] += h
            print(
                f"{variant},n{n}-m{m},{f / 1e9:.3f},{f * args.instances / 1e15:.1f},"
                + ",".join(f"{h:.2f}" for h in hours),
                flush=True,
            )
    print("# all models: " + ", ".join(f"{h:.1f} H100-hours at {r:g} TFLOP/s" for r, h in total.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
