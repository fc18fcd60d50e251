"""Sparse voxel tensors with MinkowskiEngine conventions (spec §3.1-3.2), using exact coordinate hashing.

Coordinates are int64 [V, 3] in base-voxel units (multiples of the tensor stride). Lookups pack (x, y, z)
into one int64 key (21 bits per axis, offset 2^20) and binary-search a sorted copy, so two voxels can never
collide. Kernel index k enumerates offsets with the x axis fastest; odd K is centred, K = 2 is not.
"""
from typing import Dict, Optional, Tuple

import torch

COORD_LIMIT = 1 << 20  # |coordinate| < 2^20 voxels per axis (the C++ engine's limit)


def pack_keys(coords: torch.Tensor) -> torch.Tensor:
    """One exact int64 key per coordinate row (x, y, z)."""
    c = coords.to(torch.int64) + COORD_LIMIT
    return (c[:, 0] << 42) | (c[:, 1] << 21) | c[:, 2]


def kernel_offsets(K: int, dilation: int, stride: int) -> torch.Tensor:
    """[K^3, 3] offsets, k = ix + K*iy + K*K*iz; centred for odd K, [0, K) for even K."""
    k = torch.arange(K ** 3, dtype=torch.int64)
    idx = torch.stack([k % K, (k // K) % K, k // (K * K)], dim=1)
    centre = K // 2 if K % 2 == 1 else 0
    return (idx - centre) * dilation * stride


class CoordSet:
    """A set of voxel coordinates at one tensor stride, with an exact lookup and cached neighbour maps."""

    def __init__(self, coords: torch.Tensor, stride: int):
        coords = coords.to(torch.int64).reshape(-1, 3)
        if coords.numel() and int(coords.abs().max()) >= COORD_LIMIT:
            raise ValueError(f"voxel coordinates must lie within +-{COORD_LIMIT} per axis")
        self.coords = coords
        self.stride = int(stride)
        keys = pack_keys(coords)
        self._sorted_keys, self._order = torch.sort(keys)
        if coords.shape[0] > 1 and bool((self._sorted_keys[1:] == self._sorted_keys[:-1]).any()):
            raise ValueError("duplicate coordinates in a coordinate set")
        self._maps: Dict[Tuple[int, int], torch.Tensor] = {}

    def __len__(self) -> int:
        return self.coords.shape[0]

    def lookup(self, query: torch.Tensor) -> torch.Tensor:
        """Row index of every query coordinate in this set, -1 where absent."""
        query = query.to(torch.int64).reshape(-1, 3)
        if len(self) == 0 or query.shape[0] == 0:
            return torch.full((query.shape[0],), -1, dtype=torch.int64)
        inside = (query.abs() < COORD_LIMIT).all(dim=1)
        keys = pack_keys(torch.where(inside[:, None], query, torch.zeros_like(query)))
        pos = torch.searchsorted(self._sorted_keys, keys).clamp(max=len(self) - 1)
        hit = (self._sorted_keys[pos] == keys) & inside
        return torch.where(hit, self._order[pos], torch.full_like(pos, -1))

    def neighbours(self, K: int, dilation: int) -> torch.Tensor:
        """[V, K^3] input row for every (output voxel, kernel offset) of a stride-1 conv on this set; -1 absent."""
        key = (K, dilation)
        if key not in self._maps:
            offs = kernel_offsets(K, dilation, self.stride)
            q = self.coords[:, None, :] + offs[None, :, :]
            self._maps[key] = self.lookup(q.reshape(-1, 3)).reshape(len(self), K ** 3)
        return self._maps[key]


class SparseTensor:
    """Features [V, C] on a CoordSet."""

    def __init__(self, cset: CoordSet, feats: torch.Tensor):
        if feats.shape[0] != len(cset):
            raise ValueError(f"features have {feats.shape[0]} rows for {len(cset)} coordinates")
        self.cset = cset
        self.feats = feats

    @property
    def coords(self) -> torch.Tensor:
        return self.cset.coords

    @property
    def stride(self) -> int:
        return self.cset.stride

    def with_feats(self, feats: torch.Tensor) -> "SparseTensor":
        return SparseTensor(self.cset, feats)


def voxelize(xyz: torch.Tensor, feats: torch.Tensor, voxel_size: float):
    """Voxel coordinates floor(float32(x) * float32(1/voxel_size)); voxel order = first occurrence among the
    points; voxel feature = unweighted mean of its points' features. Returns (coords, voxel_feats, point->voxel)."""
    if xyz.dtype != torch.float32 or feats.dtype != torch.float32:
        raise ValueError("voxelize: xyz and features must be float32")
    if not bool(torch.isfinite(xyz).all()) or not bool(torch.isfinite(feats).all()):
        raise ValueError("voxelize: points contain NaN or infinite values")
    scale = torch.tensor(1.0 / voxel_size, dtype=torch.float32)  # 50.0f for 2 cm
    scaled = torch.floor(xyz * scale)
    if xyz.shape[0] and float(scaled.abs().max()) >= COORD_LIMIT:
        raise ValueError(f"voxelize: a point lies beyond +-{COORD_LIMIT} voxels of the origin")
    coords, p2v = first_occurrence_unique(scaled.to(torch.int64))
    V = coords.shape[0]
    sums = torch.zeros(V, feats.shape[1], dtype=torch.float32).index_add_(0, p2v, feats)
    counts = torch.bincount(p2v, minlength=V).to(torch.float32)
    return coords, sums / counts[:, None], p2v


def first_occurrence_unique(coords: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
    """Unique rows in order of first occurrence, and the inverse index."""
    keys = pack_keys(coords)
    uniq, inverse = torch.unique(keys, return_inverse=True)
    n = coords.shape[0]
    first = torch.full((uniq.shape[0],), n, dtype=torch.int64)
    first.scatter_reduce_(0, inverse, torch.arange(n, dtype=torch.int64), reduce="amin")
    order = torch.argsort(first)
    rank = torch.empty_like(order)
    rank[order] = torch.arange(order.shape[0], dtype=torch.int64)
    return coords[first[order]], rank[inverse]


def gather_conv(feats: torch.Tensor, nbr: torch.Tensor, kernel: torch.Tensor) -> torch.Tensor:
    """out[o] = sum_k feats[nbr[o, k]] @ kernel[k] over present neighbours, k ascending."""
    out = torch.zeros(nbr.shape[0], kernel.shape[2], dtype=feats.dtype)
    for k in range(kernel.shape[0]):
        rows = torch.nonzero(nbr[:, k] >= 0).squeeze(1)
        if rows.numel():
            out[rows] += feats[nbr[rows, k]] @ kernel[k]
    return out


def conv_submanifold(x: SparseTensor, kernel: torch.Tensor, K: int, dilation: int = 1) -> SparseTensor:
    """Stride-1 conv: output set = input set. kernel [K^3, Cin, Cout], or [Cin, Cout] for K = 1."""
    if K == 1:
        return x.with_feats(x.feats @ kernel)
    return x.with_feats(gather_conv(x.feats, x.cset.neighbours(K, dilation), kernel))


def downsample_set(cset: CoordSet) -> Tuple[CoordSet, torch.Tensor]:
    """Output set of a K = 2 stride-2 conv: unique(floor(c / 2s) * 2s), in first-occurrence order, and the
    [V_out, 8] neighbour map (o + i*s, k = ix + 2 iy + 4 iz)."""
    s2 = 2 * cset.stride
    parents = torch.div(cset.coords, s2, rounding_mode="floor") * s2
    out_coords, _ = first_occurrence_unique(parents)
    out = CoordSet(out_coords, s2)
    offs = kernel_offsets(2, 1, cset.stride)
    nbr = cset.lookup((out_coords[:, None, :] + offs[None]).reshape(-1, 3)).reshape(-1, 8)
    return out, nbr


def upsample_map(coarse: CoordSet, fine: CoordSet) -> Tuple[torch.Tensor, torch.Tensor]:
    """Transposed K = 2 stride-2 conv onto a given fine set: each fine p has one coarse source
    q = floor(p / 2s) * 2s and kernel index from (p - q) / s. Returns (source row or -1, k)."""
    s = fine.stride
    if coarse.stride != 2 * s:
        raise ValueError(f"transposed conv from stride {coarse.stride} onto stride {s}")
    q = torch.div(fine.coords, 2 * s, rounding_mode="floor") * (2 * s)
    i = torch.div(fine.coords - q, s, rounding_mode="floor")
    k = i[:, 0] + 2 * i[:, 1] + 4 * i[:, 2]
    return coarse.lookup(q), k


def union_max(a_coords: torch.Tensor, a_feats: torch.Tensor, b_coords: torch.Tensor, b_feats: torch.Tensor):
    """Union of two coordinate sets (a's rows first, then b's new ones in b's order); channel-wise max where
    a coordinate is in both."""
    a_set = CoordSet(a_coords, 1)
    idx = a_set.lookup(b_coords)
    feats = a_feats.clone()
    both = idx >= 0
    feats[idx[both]] = torch.maximum(feats[idx[both]], b_feats[both])
    return torch.cat([a_coords, b_coords[~both]]), torch.cat([feats, b_feats[~both]])


def box_select(coords: torch.Tensor, lo: torch.Tensor, hi: torch.Tensor) -> torch.Tensor:
    """Rows with lo <= coord <= hi on all three axes (inclusive), as a boolean mask."""
    c = coords.to(torch.float64)
    return ((c >= lo[None]) & (c <= hi[None])).all(dim=1)
