"""Res16UNet34C (spec §3.3) with configurable channel / block sizes; encoder and decoder halves are separate
so the memory adapters can sit between them."""
from typing import Dict

import torch
from torch import nn

from . import sparse
from .config import ModelConfig
from .layers import DownConv, MinkBN, SubmanifoldConv, UpConv, cat_features


class BasicBlock(nn.Module):
    """y = ReLU(BN(conv3(x))); y = BN(conv3(y)); out = ReLU(y + shortcut), shortcut = BN(conv1x1(x)) if Cin != C."""

    def __init__(self, cin: int, c: int):
        super().__init__()
        self.conv1 = SubmanifoldConv(cin, c, 3)
        self.norm1 = MinkBN(c)
        self.conv2 = SubmanifoldConv(c, c, 3)
        self.norm2 = MinkBN(c)
        self.downsample = nn.Sequential(SubmanifoldConv(cin, c, 1), MinkBN(c)) if cin != c else None

    def forward(self, x: sparse.SparseTensor) -> sparse.SparseTensor:
        y = self.norm1(self.conv1(x))
        y = self.norm2(self.conv2(y.with_feats(torch.relu(y.feats))))
        short = self.downsample(x).feats if self.downsample is not None else x.feats
        return y.with_feats(torch.relu(y.feats + short))


def _stage(cin: int, c: int, blocks: int) -> nn.Sequential:
    return nn.Sequential(*[BasicBlock(cin if i == 0 else c, c) for i in range(blocks)])


def _relu(x: sparse.SparseTensor) -> sparse.SparseTensor:
    return x.with_feats(torch.relu(x.feats))


class Res16UNet34C(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        p, n, d0 = cfg.planes, cfg.layers, cfg.init_dim
        self.conv0p1s1 = SubmanifoldConv(cfg.in_channels, d0, cfg.conv0_kernel)
        self.bn0 = MinkBN(d0)
        self.conv1p1s2, self.bn1 = DownConv(d0, d0), MinkBN(d0)
        self.block1 = _stage(d0, p[0], n[0])
        self.conv2p2s2, self.bn2 = DownConv(p[0], p[0]), MinkBN(p[0])
        self.block2 = _stage(p[0], p[1], n[1])
        self.conv3p4s2, self.bn3 = DownConv(p[1], p[1]), MinkBN(p[1])
        self.block3 = _stage(p[1], p[2], n[2])
        self.conv4p8s2, self.bn4 = DownConv(p[2], p[2]), MinkBN(p[2])
        self.block4 = _stage(p[2], p[3], n[3])
        self.convtr4p16s2, self.bntr4 = UpConv(p[3], p[4]), MinkBN(p[4])
        self.block5 = _stage(p[4] + p[2], p[4], n[4])
        self.convtr5p8s2, self.bntr5 = UpConv(p[4], p[5]), MinkBN(p[5])
        self.block6 = _stage(p[5] + p[1], p[5], n[5])
        self.convtr6p4s2, self.bntr6 = UpConv(p[5], p[6]), MinkBN(p[6])
        self.block7 = _stage(p[6] + p[0], p[6], n[6])
        self.convtr7p2s2, self.bntr7 = UpConv(p[6], p[7]), MinkBN(p[7])
        self.block8 = _stage(p[7] + d0, p[7], n[7])

    def encode(self, x: sparse.SparseTensor) -> Dict[str, sparse.SparseTensor]:
        out_p1 = _relu(self.bn0(self.conv0p1s1(x)))
        b1 = self.block1(_relu(self.bn1(self.conv1p1s2(out_p1))))
        b2 = self.block2(_relu(self.bn2(self.conv2p2s2(b1))))
        b3 = self.block3(_relu(self.bn3(self.conv3p4s2(b2))))
        b4 = self.block4(_relu(self.bn4(self.conv4p8s2(b3))))
        return {"out_p1": out_p1, "b1p2": b1, "b2p4": b2, "b3p8": b3, "b4p16": b4}

    def decode(self, out_p1, b1, b2, b3, b4) -> sparse.SparseTensor:
        """Skips b1..b3 and the input b4 are the (adapted) encoder levels; output = block8 (point_dim channels)."""
        y = _relu(self.bntr4(self.convtr4p16s2(b4, b3.cset)))
        y = self.block5(cat_features(y, b3))
        y = _relu(self.bntr5(self.convtr5p8s2(y, b2.cset)))
        y = self.block6(cat_features(y, b2))
        y = _relu(self.bntr6(self.convtr6p4s2(y, b1.cset)))
        y = self.block7(cat_features(y, b1))
        y = _relu(self.bntr7(self.convtr7p2s2(y, out_p1.cset)))
        return self.block8(cat_features(y, out_p1))
