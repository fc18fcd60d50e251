"""Training-speed versions of the reference's sparse convolutions: the same sums, computed as one gather
(im2col) and one matrix product per layer instead of one small product per kernel offset (27-125 per layer),
which is ~10x faster forward and backward on the CPU. `install()` swaps them into esam_ref for training only;
the reference itself (the parity oracle) keeps its per-offset order. tests/test_fast_sparse.py checks both agree."""
import torch

from esam_ref import layers, sparse

_reference_gather_conv = sparse.gather_conv
_reference_upconv_forward = layers.UpConv.forward


def gather_conv_im2col(feats: torch.Tensor, nbr: torch.Tensor, kernel: torch.Tensor) -> torch.Tensor:
    """out[o] = sum_k feats[nbr[o, k]] @ kernel[k] over present neighbours (nbr -1 = absent)."""
    V, K = nbr.shape
    cin, cout = kernel.shape[1], kernel.shape[2]
    padded = torch.cat([feats, feats.new_zeros(1, cin)])                 # row V_in = zeros for absent neighbours
    idx = torch.where(nbr >= 0, nbr, torch.full_like(nbr, feats.shape[0]))
    cols = padded.index_select(0, idx.reshape(-1)).reshape(V, K * cin)  # backward: index_add, not index_put
    return cols @ kernel.reshape(K * cin, cout)


def upconv_all_offsets(self, x: sparse.SparseTensor, target: sparse.CoordSet) -> sparse.SparseTensor:
    """Transposed K = 2 conv: every coarse voxel times all 8 kernels, then each fine voxel picks its one."""
    src, k = sparse.upsample_map(x.cset, target)
    cin, cout = self.kernel.shape[1], self.kernel.shape[2]
    every = (x.feats @ self.kernel.permute(1, 0, 2).reshape(cin, 8 * cout)).reshape(-1, 8, cout)
    every = torch.cat([every, every.new_zeros(1, 8, cout)])              # absent source -> zeros
    src = torch.where(src >= 0, src, torch.full_like(src, x.feats.shape[0]))
    flat = every.reshape(-1, cout).index_select(0, src * 8 + k)
    return sparse.SparseTensor(target, flat)


def install() -> None:
    sparse.gather_conv = gather_conv_im2col
    layers.UpConv.forward = upconv_all_offsets


def uninstall() -> None:
    sparse.gather_conv = _reference_gather_conv
    layers.UpConv.forward = _reference_upconv_forward
