"""The image builder with Adaptive Resolution Scaling (ARS), paper Section 3.2.

A node at (x, y) in [0,1]^2 with cluster label c sets pixel (row, col) = (floor(y (W-1)),
floor(x (W-1))) to c + 1 (the authors' code); the background is 0.  The side is
W = H = ceil(alpha sqrt(N) / w) w with N the number of points, alpha = 10 and patch w = 16:
48 px at N = 21, 112 at N = 101, 144 at N = 201.  Where two nodes share a pixel the larger
value wins (deterministic; the authors' loop keeps the last one written).
"""

from __future__ import annotations

import math

import torch

ALPHA = 10.0
PATCH = 16


def ars_side(n_points: int, alpha: float = ALPHA, patch: int = PATCH) -> int:
    """Image side W = H = ceil(alpha sqrt(N) / patch) * patch."""
    return math.ceil(alpha * math.sqrt(n_points) / patch) * patch


def ars_sides(n_points: torch.Tensor, alpha: float = ALPHA, patch: int = PATCH) -> torch.Tensor:
    """:func:`ars_side` of every instance at once (float64: the same rounding as ``math``)."""
    return torch.ceil(alpha * torch.sqrt(n_points.double()) / patch).long() * patch


def pixel_of(coords: torch.Tensor, side: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(row, col) of every node: (floor(y (W-1)), floor(x (W-1))); ``side`` broadcasts over nodes."""
    scale = (side - 1).to(coords.dtype)
    row = torch.floor(coords[..., 1] * scale).long()
    col = torch.floor(coords[..., 0] * scale).long()
    return row, col


def build_images(
    coords: torch.Tensor, labels: torch.Tensor, node_mask: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Images [B,1,S,S] (S = the largest ARS side in the batch, zero padded) and the side of
    each instance [B].  Padding nodes draw nothing."""
    n_points = node_mask.sum(dim=1)
    sides = ars_sides(n_points)
    S = int(sides.max())
    row, col = pixel_of(coords.clamp(0.0, 1.0), sides[:, None])
    flat = row * S + col
    values = torch.where(node_mask, labels + 1, torch.zeros_like(labels)).to(coords.dtype)
    img = torch.zeros(coords.shape[0], S * S, dtype=coords.dtype, device=coords.device)
    img = img.scatter_reduce(1, flat, values, reduce="amax", include_self=True)
    return img.view(-1, 1, S, S), sides
