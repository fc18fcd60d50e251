"""Merge head (spec §7.1): f = normalise2(N2(Lin(ReLU(N1(Lin(q)))))), N = LayerNorm (ESAM-E) or BatchNorm1d (ESAM)."""
import torch
from torch import nn
from torch.nn import functional as F

from .layers import batch_norm_eval


class MergeHead(nn.Module):
    def __init__(self, d_in: int, hidden: int, d_out: int, norm: str):
        super().__init__()
        def make_norm(c):
            return nn.LayerNorm(c) if norm == "layer" else nn.BatchNorm1d(c, eps=1e-5)
        self.net = nn.Sequential(nn.Linear(d_in, hidden), make_norm(hidden), nn.ReLU(), nn.Linear(hidden, d_out),
                                 make_norm(d_out))

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        x = q
        for m in self.net:
            x = batch_norm_eval(m, x) if isinstance(m, nn.BatchNorm1d) else m(x)
        return F.normalize(x, p=2.0, dim=1, eps=1e-12)
