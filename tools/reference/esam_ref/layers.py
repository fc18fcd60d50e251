"""Sparse-conv and BatchNorm modules with MinkowskiEngine parameter names (`.kernel`, `.bn.*`)."""
import torch
from torch import nn
from torch.nn import functional as F

from . import sparse


class Calibration:
    """When active, every BatchNorm sets its running statistics from the batch it sees (perturbed by a seeded
    generator) before applying them: random weights whose activations neither explode nor vanish."""
    rng = None  # an esam_ref.rng.Rng while calibrating


def _calibrate(bn: nn.BatchNorm1d, x: torch.Tensor) -> None:
    rng = Calibration.rng
    C = x.shape[1]
    mean = x.mean(0) if x.shape[0] else torch.zeros(C)
    var = x.var(0, unbiased=False) if x.shape[0] > 1 else torch.ones(C)
    var = var.clamp_min(1e-4)
    noise = torch.from_numpy(rng.normal((2, C)).astype("float32"))
    bn.running_mean.copy_(mean + 0.1 * var.sqrt() * noise[0])
    bn.running_var.copy_(var * torch.exp(0.2 * noise[1]))
    bn.num_batches_tracked.fill_(int(rng.integers(1, 100000)[0]) + 1)


def batch_norm_eval(bn: nn.BatchNorm1d, x: torch.Tensor) -> torch.Tensor:
    """Eval-mode BatchNorm from the definition: (x - mean) / sqrt(var + eps) * weight + bias. In training mode
    (tools/train) batch statistics over the rows, updating the running ones; fewer than 2 rows use the running ones."""
    if bn.training and x.shape[0] > 1:
        return F.batch_norm(x, bn.running_mean, bn.running_var, bn.weight, bn.bias, True, bn.momentum, bn.eps)
    if Calibration.rng is not None:
        _calibrate(bn, x)
    return (x - bn.running_mean) / torch.sqrt(bn.running_var + bn.eps) * bn.weight + bn.bias


class MinkBN(nn.Module):
    """MinkowskiBatchNorm: a BatchNorm1d under `.bn`, applied to the features."""

    def __init__(self, channels: int):
        super().__init__()
        self.bn = nn.BatchNorm1d(channels, eps=1e-5)

    def forward(self, x: sparse.SparseTensor) -> sparse.SparseTensor:
        return x.with_feats(batch_norm_eval(self.bn, x.feats))


class MinkReLU(nn.Module):
    def forward(self, x: sparse.SparseTensor) -> sparse.SparseTensor:
        return x.with_feats(torch.relu(x.feats))


class SubmanifoldConv(nn.Module):
    """Stride-1 sparse conv, no bias; kernel [K^3, Cin, Cout] or 2-D [Cin, Cout] for K = 1."""

    def __init__(self, cin: int, cout: int, K: int, dilation: int = 1):
        super().__init__()
        self.K, self.dilation = K, dilation
        shape = (cin, cout) if K == 1 else (K ** 3, cin, cout)
        self.kernel = nn.Parameter(torch.zeros(shape))

    def forward(self, x: sparse.SparseTensor) -> sparse.SparseTensor:
        return sparse.conv_submanifold(x, self.kernel, self.K, self.dilation)


class DownConv(nn.Module):
    """K = 2, stride-2 sparse conv (offsets {0, s}^3, not centred)."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.kernel = nn.Parameter(torch.zeros(8, cin, cout))

    def forward(self, x: sparse.SparseTensor) -> sparse.SparseTensor:
        out_set, nbr = sparse.downsample_set(x.cset)
        return sparse.SparseTensor(out_set, sparse.gather_conv(x.feats, nbr, self.kernel))


class UpConv(nn.Module):
    """Transposed K = 2, stride-2 conv onto the encoder's coordinate set at the finer stride."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.kernel = nn.Parameter(torch.zeros(8, cin, cout))

    def forward(self, x: sparse.SparseTensor, target: sparse.CoordSet) -> sparse.SparseTensor:
        src, k = sparse.upsample_map(x.cset, target)
        out = torch.zeros(len(target), self.kernel.shape[2], dtype=x.feats.dtype)
        for kk in range(8):
            rows = torch.nonzero((k == kk) & (src >= 0)).squeeze(1)
            if rows.numel():
                out[rows] = x.feats[src[rows]] @ self.kernel[kk]
        return sparse.SparseTensor(target, out)


def cat_features(a: sparse.SparseTensor, b: sparse.SparseTensor) -> sparse.SparseTensor:
    if a.cset is not b.cset:
        raise ValueError("concatenation needs tensors on the same coordinate set")
    return a.with_feats(torch.cat([a.feats, b.feats], dim=1))
