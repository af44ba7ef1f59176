"""Padded tensor batches of GTSP instances: what the model and the decoder read.

One :class:`ProblemBatch` holds B instances of possibly different sizes, padded to the largest:
``labels`` are cluster indices 0..m-1 where cluster 0 is the start cluster (the depot in the
paper's families; the smallest cluster of a GTSPLIB instance), and ``prefix`` holds the forced
first nodes of every rollout (the multi-start).  The scale-family generator here follows the
rule of :mod:`gtspbench.instances.families` (depot uniform, n uniform points, random membership with
every cluster non-empty), batched in torch so that training draws instances on the fly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from gtspbench.instance import Instance


@dataclass
class ProblemBatch:
    """B padded instances and P rollouts each.

    coords [B,N,2] float32 (model coordinates, in [0,1]^2), labels [B,N] int64 (cluster of each
    node, 0 = start cluster; 0 on padding), node_mask [B,N] bool (real node), n_clusters [B]
    int64 (m, start cluster included), prefix [B,P,L] int64 (forced nodes of each rollout),
    prefix_len [B] int64 (how many prefix steps are forced), rollout_mask [B,P] bool (real rollout).
    """

    coords: torch.Tensor
    labels: torch.Tensor
    node_mask: torch.Tensor
    n_clusters: torch.Tensor
    prefix: torch.Tensor
    prefix_len: torch.Tensor
    rollout_mask: torch.Tensor

    @property
    def batch_size(self) -> int:
        return int(self.coords.shape[0])

    def to(self, device: torch.device | str) -> ProblemBatch:
        return ProblemBatch(*(getattr(self, f).to(device) for f in FIELDS))

    def slice(self, lo: int, hi: int) -> ProblemBatch:
        return ProblemBatch(*(getattr(self, f)[lo:hi] for f in FIELDS))

    def augmented(self, times: int) -> ProblemBatch:
        """The batch ``times`` over, block a (rows a*B..(a+1)*B-1) under the a-th dihedral
        symmetry of the unit square: POMO's x8 augmentation in one batch."""
        tiled = ProblemBatch(*(getattr(self, f).repeat(times, *[1] * (getattr(self, f).dim() - 1)) for f in FIELDS))
        B = self.batch_size
        tiled.coords = torch.cat([dihedral(self.coords, a) for a in range(times)], dim=0)
        assert tiled.coords.shape[0] == times * B
        return tiled

    def repeat_rollouts(self, times: int) -> ProblemBatch:
        """Each rollout ``times`` times in a row (several sampled tours per start)."""
        return ProblemBatch(
            self.coords,
            self.labels,
            self.node_mask,
            self.n_clusters,
            self.prefix.repeat_interleave(times, dim=1),
            self.prefix_len,
            self.rollout_mask.repeat_interleave(times, dim=1),
        )


FIELDS = ("coords", "labels", "node_mask", "n_clusters", "prefix", "prefix_len", "rollout_mask")


def rollouts_for(n_points: int) -> int:
    """The paper's number of rollouts: k = int(n / 4), n the non-depot nodes (at least 1)."""
    return max(1, n_points // 4)


def nearest_prefix(coords: torch.Tensor, start: torch.Tensor, allowed: torch.Tensor, k: int) -> torch.Tensor:
    """[B,k',2] prefixes (start, j-th nearest allowed node of start), k' = min(k, fewest allowed):
    the paper's multi-start (start = the depot, allowed = every other node)."""
    origin = torch.gather(coords, 1, start.view(-1, 1, 1).expand(-1, 1, 2))
    d = torch.linalg.vector_norm(coords - origin, dim=-1).masked_fill(~allowed, float("inf"))
    k_eff = min(k, int(allowed.sum(dim=1).min()))
    near = torch.topk(d, k_eff, dim=1, largest=False).indices  # sorted nearest first
    return torch.stack([start.view(-1, 1).expand(-1, k_eff), near], dim=-1)


def depot_prefix(coords: torch.Tensor, node_mask: torch.Tensor, k: int) -> torch.Tensor:
    """Prefixes (depot 0, j-th nearest neighbour of the depot) for a batch with the depot at 0."""
    allowed = node_mask.clone()
    allowed[:, 0] = False
    return nearest_prefix(coords, torch.zeros(coords.shape[0], dtype=torch.long), allowed, k)


def random_scale_batch(batch: int, n: int, m: int, generator: torch.Generator) -> ProblemBatch:
    """``batch`` scale-family instances (n points, m clusters besides the depot's), the rule of
    ``gtspbench.instances.families`` drawn from a torch generator: depot + n uniform points, labels one
    distinct vertex per cluster and the rest uniform, shuffled; depot label 0, others 1..m."""
    coords = torch.rand(batch, n + 1, 2, generator=generator)
    base = torch.arange(m).expand(batch, m)
    rest = torch.randint(0, m, (batch, n - m), generator=generator)
    labels = torch.cat([base, rest], dim=1)
    perm = torch.argsort(torch.rand(batch, n, generator=generator), dim=1)
    labels = torch.gather(labels, 1, perm) + 1
    labels = torch.cat([torch.zeros(batch, 1, dtype=torch.long), labels], dim=1)
    node_mask = torch.ones(batch, n + 1, dtype=torch.bool)
    k = rollouts_for(n)
    return ProblemBatch(
        coords,
        labels,
        node_mask,
        torch.full((batch,), m + 1),
        depot_prefix(coords, node_mask, k),
        torch.full((batch,), 2),
        torch.ones(batch, k, dtype=torch.bool),
    )


def model_coords(instance: Instance) -> np.ndarray:
    """Coordinates as the model sees them: the instance's own if they lie in [0,1]^2 (the
    families), else shifted and scaled isotropically (one factor for x and y) into [0,1]^2."""
    xy = np.asarray(instance.coords, dtype=np.float64)
    if xy.min() >= 0.0 and xy.max() <= 1.0:
        return xy
    lo = xy.min(axis=0)
    span = float((xy.max(axis=0) - lo).max()) or 1.0
    return (xy - lo) / span


def start_labels(instance: Instance) -> tuple[np.ndarray, int]:
    """(labels, start cluster): with a depot, the instance's clusters with the depot's cluster
    renumbered 0; without one, the smallest cluster becomes 0 (its vertices are the starts)."""
    start = (
        int(instance.cluster_of[instance.depot])
        if instance.depot is not None
        else int(np.argmin(instance.cluster_sizes))
    )
    lab = instance.cluster_of.copy()
    lab[instance.cluster_of == 0] = start
    lab[instance.cluster_of == start] = 0
    return lab, start


def instances_batch(instances: list[Instance], starts: int | None = None) -> ProblemBatch:
    """Pad ``instances`` into one batch.  With a depot: P = ``starts`` (default int(n/4), n the
    other vertices) rollouts (depot, j-th nearest neighbour).  Without: the same from every
    vertex of the smallest cluster (its k nearest vertices of other clusters, k = ``starts`` or
    int(n/4)): |smallest cluster| x k rollouts."""
    B = len(instances)
    N = max(inst.n for inst in instances)
    coords = torch.zeros(B, N, 2)
    labels = torch.zeros(B, N, dtype=torch.long)
    node_mask = torch.zeros(B, N, dtype=torch.bool)
    n_clusters = torch.zeros(B, dtype=torch.long)
    prefixes, prefix_len = [], torch.zeros(B, dtype=torch.long)
    for b, inst in enumerate(instances):
        lab, start = start_labels(inst)
        coords[b, : inst.n] = torch.tensor(model_coords(inst), dtype=torch.float32)  # a copy
        labels[b, : inst.n] = torch.from_numpy(lab)
        node_mask[b, : inst.n] = True
        n_clusters[b] = inst.m
        own = (coords[b : b + 1, : inst.n], node_mask[b : b + 1, : inst.n])
        if inst.depot is not None and inst.depot != 0:  # the families' layout
            raise ValueError(f"{inst.name}: depot must be vertex 0, got {inst.depot}")
        if inst.m == 1:
            verts = torch.from_numpy(inst.clusters[0].copy())[:1]
            pre, prefix_len[b] = torch.stack([verts, verts], dim=-1), 1
        elif inst.depot is not None:
            pre, prefix_len[b] = depot_prefix(*own, starts or rollouts_for(inst.n - 1))[0], 2
        else:  # each vertex of the smallest cluster, then its nearest nodes of other clusters
            verts = torch.from_numpy(inst.clusters[start].copy())
            k = starts or rollouts_for(inst.n)
            other = (labels[b : b + 1, : inst.n] != 0).expand(len(verts), -1)
            pre = nearest_prefix(own[0].expand(len(verts), -1, -1), verts, other, k).reshape(-1, 2)
            prefix_len[b] = 2
        prefixes.append(pre)
    P = max(p.shape[0] for p in prefixes)
    prefix = torch.zeros(B, P, 2, dtype=torch.long)
    rollout_mask = torch.zeros(B, P, dtype=torch.bool)
    for b, pre in enumerate(prefixes):
        prefix[b, : pre.shape[0]] = pre
        prefix[b, pre.shape[0] :] = pre[0]
        rollout_mask[b, : pre.shape[0]] = True
    return ProblemBatch(coords, labels, node_mask, n_clusters, prefix, prefix_len, rollout_mask)


def dihedral(coords: torch.Tensor, which: int) -> torch.Tensor:
    """The ``which``-th of POMO's 8 symmetries of the unit square (distances unchanged)."""
    x, y = coords[..., 0], coords[..., 1]
    a, b = [(x, y), (1 - x, y), (x, 1 - y), (1 - x, 1 - y), (y, x), (1 - y, x), (y, 1 - x), (1 - y, 1 - x)][which]
    return torch.stack([a, b], dim=-1)
