"""Multi-start construction of GTSP tours with cluster masking, batched over padded instances.

Every rollout starts with its forced prefix (the depot and one of its k nearest neighbours, or
a vertex of the smallest cluster), then picks one node per step, greedily or by sampling, among
the nodes whose cluster is not yet visited; choosing a node masks its whole cluster.  A rollout
that has visited all its clusters repeats its last node (zero length, zero log-probability), so
instances with different m share one loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from solvers.mmfl.model import MMFLModel
from solvers.mmfl.problem import ProblemBatch


@dataclass
class Rollouts:
    """nodes [B,P,T] (tour of each rollout, padded by repeating its last node), lengths [B,P]
    (Euclidean in model coordinates, closed), log_prob [B,P] (sum over the free steps)."""

    nodes: torch.Tensor
    lengths: torch.Tensor
    log_prob: torch.Tensor


def tour_lengths(coords: torch.Tensor, nodes: torch.Tensor) -> torch.Tensor:
    """Closed Euclidean length of every rollout: coords [B,N,2], nodes [B,P,T] -> [B,P]."""
    B, P, T = nodes.shape
    xy = torch.gather(coords, 1, nodes.reshape(B, P * T, 1).expand(-1, -1, 2)).view(B, P, T, 2)
    step = torch.linalg.vector_norm(xy - torch.roll(xy, -1, dims=2), dim=-1)
    return step.sum(-1)


def construct(
    model: MMFLModel, batch: ProblemBatch, sample: bool, generator: torch.Generator | None = None
) -> Rollouts:
    """Run every rollout of ``batch`` to a complete tour (one node of each cluster)."""
    cache = model.encode(batch.coords, batch.labels, batch.node_mask)
    B, N = batch.labels.shape
    P = batch.prefix.shape[1]
    device = batch.coords.device
    M = int(batch.n_clusters.max())
    labels = batch.labels.unsqueeze(1).expand(B, P, N)
    visited = torch.zeros(B, P, M, dtype=torch.bool, device=device)
    pad = ~batch.node_mask.unsqueeze(1)
    need = batch.n_clusters.view(B, 1)
    bidx = torch.arange(B, device=device).view(B, 1)
    pidx = torch.arange(P, device=device).view(1, P)
    log_prob = torch.zeros(B, P, device=device)
    last = batch.prefix[:, :, 0]
    steps = []
    for t in range(M):
        done = visited.sum(-1) >= need  # [B,P]
        forced = (t < batch.prefix_len).view(B, 1).expand(B, P)
        chosen = batch.prefix[:, :, t] if t < batch.prefix.shape[2] else last
        free = ~forced & ~done
        if bool(free.any()):
            allowed = ~(torch.gather(visited, 2, labels) | pad)  # [B,P,N]
            allowed = allowed | (~free).unsqueeze(-1) & (torch.arange(N, device=device) == 0)
            logits = model.decoder.logits(cache, last, allowed)
            logp = torch.log_softmax(logits.float(), dim=-1)  # float32 under autocast too
            if sample:
                pick = torch.multinomial(logp.exp().view(B * P, N), 1, generator=generator).view(B, P)
            else:
                pick = logp.argmax(-1)
            chosen = torch.where(free, pick, chosen)
            step_lp = torch.gather(logp, 2, pick.unsqueeze(-1)).squeeze(-1)
            log_prob = log_prob + torch.where(free, step_lp, torch.zeros_like(step_lp))
        chosen = torch.where(done, last, chosen)
        visited[bidx, pidx, torch.gather(batch.labels, 1, chosen)] |= ~done
        steps.append(chosen)
        last = chosen
    nodes = torch.stack(steps, dim=-1)
    return Rollouts(nodes, tour_lengths(batch.coords, nodes), log_prob)
