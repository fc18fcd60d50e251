"""Geometric-aware pooling of point features to superpoints (spec §4)."""
import torch
from torch import nn


def segment_mean(x: torch.Tensor, ids: torch.Tensor, M: int) -> torch.Tensor:
    sums = torch.zeros(M, x.shape[1], dtype=x.dtype).index_add_(0, ids, x)
    return sums / torch.bincount(ids, minlength=M).to(x.dtype)[:, None]


def segment_max(x: torch.Tensor, ids: torch.Tensor, M: int) -> torch.Tensor:
    out = torch.full((M, x.shape[1]), -torch.inf, dtype=x.dtype)
    return out.scatter_reduce_(0, ids[:, None].expand(-1, x.shape[1]), x, reduce="amax")


def segment_min(x: torch.Tensor, ids: torch.Tensor, M: int) -> torch.Tensor:
    out = torch.full((M, x.shape[1]), torch.inf, dtype=x.dtype)
    return out.scatter_reduce_(0, ids[:, None].expand(-1, x.shape[1]), x, reduce="amin")


class GeoAwarePooling(nn.Module):
    def __init__(self, channels: int, mode: str = "geometric"):
        super().__init__()
        C = channels
        self.mode = mode  # "average": sp_feats = mean of the point features, w = 1 (the weights are unused)
        self.pts_proj1 = nn.Sequential(nn.Linear(3, C), nn.LayerNorm(C), nn.ReLU(), nn.Linear(C, C), nn.LayerNorm(C))
        self.pts_proj2 = nn.Sequential(nn.Linear(2 * C, C), nn.LayerNorm(C), nn.ReLU(), nn.Linear(C, 1, bias=False))

    def forward(self, xyz: torch.Tensor, feats: torch.Tensor, sp: torch.Tensor, M: int):
        """Returns (sp_feats M x C, sp_xyz M x 3, per-point weights w N)."""
        centre = segment_mean(xyz, sp, M)
        if self.mode == "average":
            return segment_mean(feats, sp, M), centre, torch.ones(xyz.shape[0], dtype=feats.dtype)
        extent = segment_max(xyz, sp, M) - segment_min(xyz, sp, M)
        diameter = extent.max(dim=1).values                     # one scalar per superpoint
        q = (xyz - centre[sp]) / (diameter[sp] + 0.01)[:, None]
        z = self.pts_proj1(q)
        g = segment_max(z, sp, M)
        w = 2.0 * torch.sigmoid(self.pts_proj2(torch.cat([z, g[sp]], dim=1))).squeeze(1)
        sp_feats = segment_mean(w[:, None] * feats, sp, M) + g
        return sp_feats, centre, w
