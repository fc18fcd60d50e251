"""The four memory-based adapters with cross-frame state (spec §3.4)."""
from typing import List, Optional, Tuple

import torch
from torch import nn

from . import sparse
from .layers import MinkBN, MinkReLU, SubmanifoldConv


class MultilevelMemory(nn.Module):
    def __init__(self, channels: List[int], scale: float = 2.5, reset_every_frame: bool = False):
        super().__init__()
        self.conv_d1 = nn.ModuleList([nn.Sequential(SubmanifoldConv(c, c, 3, 1), MinkBN(c), MinkReLU())
                                      for c in channels])
        self.conv_d3 = nn.ModuleList([nn.Sequential(SubmanifoldConv(c, c, 3, 3), MinkBN(c), MinkReLU())
                                      for c in channels])
        self.conv_convert = nn.ModuleList([nn.Sequential(SubmanifoldConv(3 * c, c, 1), MinkBN(c))
                                           for c in channels])
        self.scale = scale
        self.reset_every_frame = reset_every_frame  # the stream demo's behaviour (memory.reset() per frame)
        self.state: List[Optional[Tuple[torch.Tensor, torch.Tensor]]] = [None] * len(channels)

    def reset(self) -> None:
        self.state = [None] * len(self.conv_d1)

    def adapter(self, level: int, context: sparse.SparseTensor, current: sparse.SparseTensor) -> torch.Tensor:
        """out[c] = ReLU(F_cur[c] + BN(convert([d1(X), d3(X), mean(X)]))[c]) for every current voxel c."""
        a = self.conv_d1[level](context).feats
        b = self.conv_d3[level](context).feats
        g = context.feats.mean(dim=0, keepdim=True).expand(len(context.cset), -1)
        h = self.conv_convert[level](context.with_feats(torch.cat([a, b, g], dim=1))).feats
        rows = context.cset.lookup(current.coords)
        if bool((rows < 0).any()):
            raise AssertionError("adapter context does not contain every current voxel")
        return torch.relu(current.feats + h[rows])

    def select_context(self, mem_coords: torch.Tensor, cur_coords: torch.Tensor) -> torch.Tensor:
        """Memory voxels inside the current frame's box grown by (scale - 1) / 2 of its size per side."""
        lo = cur_coords.min(dim=0).values.to(torch.float64)
        hi = cur_coords.max(dim=0).values.to(torch.float64)
        margin = (self.scale - 1.0) / 2.0 * (hi - lo)
        return sparse.box_select(mem_coords, lo - margin, hi + margin)

    def forward(self, levels: List[sparse.SparseTensor]) -> List[sparse.SparseTensor]:
        if self.reset_every_frame:
            self.reset()
        out = []
        for i, cur in enumerate(levels):
            if self.state[i] is None:
                adapted = self.adapter(i, cur, cur)
                self.state[i] = (cur.coords.clone(), adapted.clone())  # the official aliasing: adapted, not raw
            else:
                mem_coords, mem_feats = sparse.union_max(self.state[i][0], self.state[i][1], cur.coords, cur.feats)
                sel = self.select_context(mem_coords, cur.coords)
                ctx = sparse.SparseTensor(sparse.CoordSet(mem_coords[sel], cur.stride), mem_feats[sel])
                adapted = self.adapter(i, ctx, cur)
                self.state[i] = (mem_coords, mem_feats)
            out.append(cur.with_feats(adapted))
        return out
