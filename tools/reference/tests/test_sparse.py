"""Sparse-conv conventions against a brute-force dictionary implementation written from spec §3.2."""
import itertools
import unittest

import numpy as np
import torch

from esam_ref import sparse
from esam_ref.rng import Rng


def random_coords(rng: Rng, n: int, stride: int, extent: int = 6) -> np.ndarray:
    """Unique coordinates, multiples of `stride`, spanning negative and positive values."""
    c = (rng.integers(3 * n, 2 * extent).reshape(n, 3) - extent) * stride
    _, first = np.unique(c, axis=0, return_index=True)
    return c[np.sort(first)]


def brute_offsets(K: int, dilation: int, stride: int):
    """Offsets in kernel-index order: z outermost, x fastest; odd K centred, K = 2 from 0."""
    r = range(K)
    centre = K // 2 if K % 2 else 0
    return [((ix - centre) * dilation * stride, (iy - centre) * dilation * stride, (iz - centre) * dilation * stride)
            for iz, iy, ix in itertools.product(r, r, r)]


def brute_conv(coords, feats, kernel, offsets, out_coords):
    table = {tuple(c): i for i, c in enumerate(coords.tolist())}
    out = np.zeros((len(out_coords), kernel.shape[2]))
    for o, c in enumerate(out_coords.tolist()):
        for k, off in enumerate(offsets):
            j = table.get((c[0] + off[0], c[1] + off[1], c[2] + off[2]))
            if j is not None:
                out[o] += feats[j].astype(np.float64) @ kernel[k].astype(np.float64)
    return out


def rel_err(a, b):
    return float(np.linalg.norm(np.asarray(a, np.float64) - b) / max(np.linalg.norm(b), 1e-30))


class SparseConvTest(unittest.TestCase):
    def setUp(self):
        self.rng = Rng(1234)

    def tensor(self, stride, n=150, cin=5):
        c = random_coords(self.rng, n, stride)
        f = self.rng.normal((len(c), cin)).astype(np.float32)
        return c, f, sparse.SparseTensor(sparse.CoordSet(torch.from_numpy(c), stride), torch.from_numpy(f))

    def test_submanifold_matches_brute_force(self):
        for K, dil, stride in [(3, 1, 1), (3, 3, 2), (5, 1, 1), (3, 1, 4)]:
            c, f, x = self.tensor(stride)
            kernel = self.rng.normal((K ** 3, 5, 7)).astype(np.float32)
            got = sparse.conv_submanifold(x, torch.from_numpy(kernel), K, dil).feats.numpy()
            want = brute_conv(c, f, kernel, brute_offsets(K, dil, stride), c)
            self.assertLessEqual(rel_err(got, want), 1e-6, f"K={K} dilation={dil} stride={stride}")
            self.assertGreater(np.abs(want).sum(), 0)

    def test_one_by_one_kernel_is_a_matrix(self):
        c, f, x = self.tensor(2)
        kernel = self.rng.normal((5, 3)).astype(np.float32)
        got = sparse.conv_submanifold(x, torch.from_numpy(kernel), 1).feats.numpy()
        self.assertLessEqual(rel_err(got, f.astype(np.float64) @ kernel), 1e-6)

    def test_stride2_down_matches_brute_force(self):
        for stride in (1, 2, 8):
            c, f, x = self.tensor(stride)
            kernel = self.rng.normal((8, 5, 4)).astype(np.float32)
            out_set, nbr = sparse.downsample_set(x.cset)
            got = sparse.gather_conv(x.feats, nbr, torch.from_numpy(kernel)).numpy()
            # expected output set: floor(c / 2s) * 2s, in first-occurrence order
            parents = np.floor_divide(c, 2 * stride) * 2 * stride
            _, first = np.unique(parents, axis=0, return_index=True)
            want_coords = parents[np.sort(first)]
            np.testing.assert_array_equal(out_set.coords.numpy(), want_coords)
            self.assertEqual(out_set.stride, 2 * stride)
            want = brute_conv(c, f, kernel, brute_offsets(2, 1, stride), want_coords)
            self.assertLessEqual(rel_err(got, want), 1e-6)

    def test_transposed_conv_targets_the_fine_set(self):
        from esam_ref.layers import UpConv
        stride = 2
        fine_c, _, _ = self.tensor(stride)
        fine = sparse.CoordSet(torch.from_numpy(fine_c), stride)
        coarse_set, _ = sparse.downsample_set(fine)
        coarse_f = self.rng.normal((len(coarse_set), 6)).astype(np.float32)
        up = UpConv(6, 3)
        kernel = self.rng.normal((8, 6, 3)).astype(np.float32)
        with torch.no_grad():
            up.kernel.copy_(torch.from_numpy(kernel))
        got = up(sparse.SparseTensor(coarse_set, torch.from_numpy(coarse_f)), fine).feats.detach().numpy()
        table = {tuple(c): i for i, c in enumerate(coarse_set.coords.tolist())}
        want = np.zeros((len(fine_c), 3))
        for p, c in enumerate(fine_c.tolist()):
            q = [(v // (2 * stride)) * 2 * stride for v in c]
            i = [(c[a] - q[a]) // stride for a in range(3)]
            want[p] = coarse_f[table[tuple(q)]].astype(np.float64) @ kernel[i[0] + 2 * i[1] + 4 * i[2]]
        self.assertLessEqual(rel_err(got, want), 1e-6)

    def test_voxelize_floor_first_occurrence_mean(self):
        xyz = self.rng.uniform((400, 3), -0.3, 0.3).astype(np.float32)
        xyz[10] = xyz[3]                                    # shared voxels
        xyz[11] = [-0.01, -0.0, 0.02]                       # negative: floor, not truncation
        rgb = self.rng.normal((400, 3)).astype(np.float32)
        coords, feats, p2v = sparse.voxelize(torch.from_numpy(xyz), torch.from_numpy(rgb), 0.02)
        order, sums, counts = {}, {}, {}
        for i, p in enumerate(xyz):
            key = tuple(int(np.floor(np.float32(v) * np.float32(50.0))) for v in p)
            order.setdefault(key, len(order))
            sums[key] = sums.get(key, 0) + rgb[i].astype(np.float64)
            counts[key] = counts.get(key, 0) + 1
        want_coords = np.array(list(order.keys()))
        np.testing.assert_array_equal(coords.numpy(), want_coords)
        want_feats = np.array([sums[k] / counts[k] for k in order])
        self.assertLessEqual(rel_err(feats.numpy(), want_feats), 1e-6)
        self.assertEqual(tuple(coords[p2v[11]].tolist()), (-1, 0, 1))
        with self.assertRaises(ValueError):
            bad = xyz.copy()
            bad[5, 1] = np.nan
            sparse.voxelize(torch.from_numpy(bad), torch.from_numpy(rgb), 0.02)

    def test_union_max_and_box(self):
        a = random_coords(self.rng, 60, 2)
        b = np.concatenate([a[::3], random_coords(self.rng, 40, 2, extent=9)])
        _, first = np.unique(b, axis=0, return_index=True)
        b = b[np.sort(first)]
        fa = self.rng.normal((len(a), 4)).astype(np.float32)
        fb = self.rng.normal((len(b), 4)).astype(np.float32)
        coords, feats = sparse.union_max(torch.from_numpy(a), torch.from_numpy(fa), torch.from_numpy(b),
                                         torch.from_numpy(fb))
        want = {tuple(c): f for c, f in zip(a.tolist(), fa)}
        for c, f in zip(b.tolist(), fb):
            want[tuple(c)] = np.maximum(want[tuple(c)], f) if tuple(c) in want else f
        got = {tuple(c): f for c, f in zip(coords.tolist(), feats.numpy())}
        self.assertEqual(set(got), set(want))
        for k in want:
            np.testing.assert_array_equal(got[k], want[k])
        lo, hi = torch.tensor([-4.0, -2.0, -6.0], dtype=torch.float64), torch.tensor([2.0, 4.0, 0.0], dtype=torch.float64)
        sel = sparse.box_select(torch.from_numpy(a), lo, hi).numpy()
        naive = [all(lo[i] <= c[i] <= hi[i] for i in range(3)) for c in a.tolist()]
        np.testing.assert_array_equal(sel, naive)
        self.assertTrue(0 < sel.sum() < len(a))


if __name__ == "__main__":
    unittest.main()
