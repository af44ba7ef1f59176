"""The MMFL policy network and its two ablations, as switches of one module (paper Section 3).

- graph encoder: [x, y] and the raw cluster label, each projected to d and summed, then 3
  post-LayerNorm self-attention layers (MHSA + FFN);
- image encoder (ViT): ARS image, 16x16 stride-16 convolution to d, an MLP positional encoding of
  the normalised patch grid coordinates, 3 post-LayerNorm transformer layers;
- bottleneck fusion: 3 layers; each modality appends its 10 learnable bottleneck tokens and
  cross-attends to the other's tokens (both directions at once), then LayerNorm + residual and
  FFN + residual; h_fused = h_graph + 0.5 mean(h_image), decoder context mean(h_graph) +
  0.3 mean(h_image).

Variants: ``mmfl`` (everything), ``mmfl-nofusion`` (the same combination of the two encoders'
outputs with the fusion layers removed), ``pomo`` (graph encoder only: no image at all).
Padding: every attention takes a key-padding mask; means are over real nodes / patches only.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from solvers.mmfl.image import PATCH, build_images

VARIANTS = ("mmfl", "mmfl-nofusion", "pomo")


@dataclass(frozen=True)
class ModelConfig:
    """Hyper-parameters (the paper's and the authors' code's defaults)."""

    variant: str = "mmfl"
    dim: int = 128
    heads: int = 8
    ff_dim: int = 512
    graph_layers: int = 3
    image_layers: int = 3
    fusion_layers: int = 3
    bottleneck: int = 10
    fused_image_weight: float = 0.5
    context_image_weight: float = 0.3
    clip: float = 10.0
    patch: int = PATCH

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def uses_image(self) -> bool:
        return self.variant != "pomo"

    @property
    def uses_fusion(self) -> bool:
        return self.variant == "mmfl"


def _ffn(cfg: ModelConfig) -> nn.Sequential:
    return nn.Sequential(nn.Linear(cfg.dim, cfg.ff_dim), nn.ReLU(), nn.Linear(cfg.ff_dim, cfg.dim))


def _padding(mask: torch.Tensor | None) -> torch.Tensor | None:
    """Key-padding mask for attention (true = ignore), or None when every token is real: the
    unmasked attention kernel is faster and gives the same result."""
    return None if mask is None else ~mask


def _unless_full(mask: torch.Tensor) -> torch.Tensor | None:
    """``mask`` (true = real token), or None when it is all true (no padding in the batch)."""
    return None if bool(mask.all()) else mask


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of x [B,T,d] over the tokens where mask [B,T] is true -> [B,d]."""
    w = mask.to(x.dtype).unsqueeze(-1)
    return (x * w).sum(1) / w.sum(1).clamp_min(1.0)


class EncoderLayer(nn.Module):
    """Post-LN transformer layer: h = LN(h + MHSA(h)); h = LN(h + FFN(h))."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.attn = nn.MultiheadAttention(cfg.dim, cfg.heads, batch_first=True)
        self.norm1 = nn.LayerNorm(cfg.dim)
        self.ffn = _ffn(cfg)
        self.norm2 = nn.LayerNorm(cfg.dim)

    def forward(self, h: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
        a = self.attn(h, h, h, key_padding_mask=_padding(mask), need_weights=False)[0]
        h = self.norm1(h + a)
        return self.norm2(h + self.ffn(h))


class GraphEncoder(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.xy = nn.Linear(2, cfg.dim)
        self.label = nn.Linear(1, cfg.dim)
        self.layers = nn.ModuleList(EncoderLayer(cfg) for _ in range(cfg.graph_layers))

    def forward(self, coords: torch.Tensor, labels: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        h = self.xy(coords) + self.label(labels.unsqueeze(-1).to(coords.dtype))
        padding = _unless_full(mask)
        for layer in self.layers:
            h = layer(h, padding)
        return h


class ImageEncoder(nn.Module):
    """ViT over an ARS image; patches outside an instance's own side are masked."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.patch = cfg.patch
        self.embed = nn.Conv2d(1, cfg.dim, kernel_size=cfg.patch, stride=cfg.patch)
        self.pos = nn.Sequential(nn.Linear(2, cfg.dim), nn.ReLU(), nn.Linear(cfg.dim, cfg.dim))
        self.layers = nn.ModuleList(EncoderLayer(cfg) for _ in range(cfg.image_layers))

    def forward(self, images: torch.Tensor, sides: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        z = self.embed(images)  # [B,d,G,G]
        _B, _d, G, _ = z.shape
        z = z.flatten(2).transpose(1, 2)  # [B,G*G,d], row-major patches
        grid = torch.arange(G, device=images.device)
        gi, gj = torch.meshgrid(grid, grid, indexing="ij")
        gi, gj = gi.reshape(1, -1), gj.reshape(1, -1)
        g = (sides // self.patch).unsqueeze(1)  # patches per side of each instance
        mask = (gi < g) & (gj < g)
        pos_in = torch.stack([gi / g, gj / g], dim=-1).to(z.dtype)
        z = z + self.pos(pos_in)
        attn_mask = _unless_full(mask)
        for layer in self.layers:
            z = layer(z, attn_mask)
        return z, mask


class FusionLayer(nn.Module):
    """Bidirectional cross-attention between [h_graph; b_graph] and [h_image; b_image]."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.g_attn = nn.MultiheadAttention(cfg.dim, cfg.heads, batch_first=True)
        self.i_attn = nn.MultiheadAttention(cfg.dim, cfg.heads, batch_first=True)
        self.g_norm, self.i_norm = nn.LayerNorm(cfg.dim), nn.LayerNorm(cfg.dim)
        self.g_ffn, self.i_ffn = _ffn(cfg), _ffn(cfg)

    def forward(self, g_in, g_mask, i_in, i_mask):
        g_out = self.g_attn(g_in, i_in, i_in, key_padding_mask=_padding(i_mask), need_weights=False)[0]
        i_out = self.i_attn(i_in, g_in, g_in, key_padding_mask=_padding(g_mask), need_weights=False)[0]
        g = self.g_norm(g_in + g_out)
        i = self.i_norm(i_in + i_out)
        return g + self.g_ffn(g), i + self.i_ffn(i)


class Fusion(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.b_graph = nn.Parameter(torch.randn(cfg.bottleneck, cfg.dim) * 0.02)
        self.b_image = nn.Parameter(torch.randn(cfg.bottleneck, cfg.dim) * 0.02)
        self.layers = nn.ModuleList(FusionLayer(cfg) for _ in range(cfg.fusion_layers))

    def forward(self, h_g, g_mask, h_i, i_mask):
        B, n, nb = h_g.shape[0], h_g.shape[1], self.b_graph.shape[0]
        ones = torch.ones(B, nb, dtype=torch.bool, device=h_g.device)
        g = torch.cat([h_g, self.b_graph.expand(B, -1, -1)], dim=1)
        i = torch.cat([h_i, self.b_image.expand(B, -1, -1)], dim=1)
        gm = _unless_full(torch.cat([g_mask, ones], dim=1))
        im = _unless_full(torch.cat([i_mask, ones], dim=1))
        for layer in self.layers:
            g, i = layer(g, gm, i, im)
        return g[:, :n], i[:, : h_i.shape[1]]


class Decoder(nn.Module):
    """POMO's decoder with MMFL's query: q = W_graph g + W_last h_last; a multi-head glimpse
    over the unmasked nodes; then C tanh(q' . W_K h_i / sqrt(d)) over them."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        d = cfg.dim
        self.q_graph = nn.Linear(d, d, bias=False)
        self.q_last = nn.Linear(d, d, bias=False)
        self.k = nn.Linear(d, d, bias=False)
        self.v = nn.Linear(d, d, bias=False)
        self.combine = nn.Linear(d, d)
        self.k_single = nn.Linear(d, d, bias=False)

    def precompute(self, h: torch.Tensor, context: torch.Tensor) -> dict:
        B, N, d = h.shape
        H = self.cfg.heads
        split = lambda t: t.view(B, N, H, d // H).transpose(1, 2)  # [B,H,N,dh]
        return {
            "ql": self.q_last(h),
            "k": split(self.k(h)),
            "v": split(self.v(h)),
            "ks": self.k_single(h),
            "qg": self.q_graph(context).unsqueeze(1),
        }

    def logits(self, cache: dict, last: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Clipped, masked compatibilities [B,P,N]; ``last`` [B,P] nodes, ``mask`` [B,P,N] true = allowed."""
        ql = cache["ql"]  # W_last h of every node, once per encoding (a row gather per step)
        B, _N, d = ql.shape
        H, P = self.cfg.heads, last.shape[1]
        q_last = torch.gather(ql, 1, last.unsqueeze(-1).expand(-1, -1, d))
        q = (cache["qg"] + q_last).view(B, P, H, d // H).transpose(1, 2)
        att = torch.nn.functional.scaled_dot_product_attention(q, cache["k"], cache["v"], attn_mask=mask.unsqueeze(1))
        glimpse = self.combine(att.transpose(1, 2).reshape(B, P, d))
        score = torch.matmul(glimpse, cache["ks"].transpose(1, 2)) / d**0.5
        score = self.cfg.clip * torch.tanh(score)
        return score.masked_fill(~mask, float("-inf"))


class MMFLModel(nn.Module):
    """Encoders (per variant) + decoder.  ``encode`` runs once per instance batch."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        if cfg.variant not in VARIANTS:
            raise ValueError(f"unknown variant {cfg.variant!r}; known: {VARIANTS}")
        self.cfg = cfg
        self.graph = GraphEncoder(cfg)
        self.image = ImageEncoder(cfg) if cfg.uses_image else None
        self.fusion = Fusion(cfg) if cfg.uses_fusion else None
        self.decoder = Decoder(cfg)

    def encode(self, coords: torch.Tensor, labels: torch.Tensor, node_mask: torch.Tensor) -> dict:
        """Node embeddings [B,N,d] for the decoder and its precomputed keys."""
        h_g = self.graph(coords, labels, node_mask)
        if self.image is None:
            return self.decoder.precompute(h_g, masked_mean(h_g, node_mask))
        images, sides = build_images(coords, labels, node_mask)
        h_i, i_mask = self.image(images, sides)
        if self.fusion is not None:
            h_g, h_i = self.fusion(h_g, node_mask, h_i, i_mask)
        img_mean = masked_mean(h_i, i_mask)
        h = h_g + self.cfg.fused_image_weight * img_mean.unsqueeze(1)
        context = masked_mean(h_g, node_mask) + self.cfg.context_image_weight * img_mean
        return self.decoder.precompute(h, context)


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
