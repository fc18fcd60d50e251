"""The training-speed sparse convolutions give the reference's sums and gradients (fp32, normalised error <= 1e-6)."""
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "reference"))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from esam_ref import layers, sparse  # noqa: E402
from esam_train import fast_sparse  # noqa: E402


def nmse(a, b):
    a, b = a.detach().double(), b.detach().double()
    return float(((a - b) ** 2).sum() / max(float((b ** 2).sum()), 1e-30))


def random_set(gen, n, stride, extent=5):
    c = (torch.randint(-extent, extent + 1, (3 * n, 3), generator=gen) * stride).numpy()
    _, first = np.unique(c, axis=0, return_index=True)
    return sparse.CoordSet(torch.from_numpy(c[np.sort(first)][:n]), stride)


class FastSparseTest(unittest.TestCase):
    def setUp(self):
        fast_sparse.uninstall()
        self.gen = torch.Generator().manual_seed(7)

    def tearDown(self):
        fast_sparse.uninstall()

    def compare(self, run):
        """run() -> (output, list of leaf tensors); reference vs fast, values and gradients."""
        fast_sparse.uninstall()
        ref_out, ref_leaves = run()
        ref_out.pow(2).sum().backward()
        fast_sparse.install()
        out, leaves = run()
        out.pow(2).sum().backward()
        self.assertLessEqual(nmse(out, ref_out), 1e-6)
        for a, b in zip(leaves, ref_leaves):
            self.assertLessEqual(nmse(a.grad, b.grad), 1e-6)

    def test_submanifold_conv_with_missing_neighbours(self):
        cset = random_set(self.gen, 150, 2)
        feats0 = torch.randn(len(cset), 5, generator=self.gen)
        kernel0 = torch.randn(27, 5, 7, generator=self.gen)

        def run():
            f, k = feats0.clone().requires_grad_(), kernel0.clone().requires_grad_()
            return sparse.conv_submanifold(sparse.SparseTensor(cset, f), k, 3, 1).feats, [f, k]
        self.compare(run)
        nbr = cset.neighbours(3, 1)
        self.assertTrue(bool((nbr < 0).any()) and bool((nbr >= 0).sum() > len(cset)))  # a real sparse case

    def test_down_and_transposed_conv(self):
        fine = random_set(self.gen, 200, 1)
        feats0 = torch.randn(len(fine), 4, generator=self.gen)
        down = layers.DownConv(4, 6)
        up = layers.UpConv(6, 3)
        with torch.no_grad():
            down.kernel.copy_(torch.randn(8, 4, 6, generator=self.gen))
            up.kernel.copy_(torch.randn(8, 6, 3, generator=self.gen))

        def run():
            down.zero_grad(), up.zero_grad()
            f = feats0.clone().requires_grad_()
            coarse = down(sparse.SparseTensor(fine, f))
            return up(coarse, fine).feats, [f, down.kernel, up.kernel]
        self.compare(run)

    def test_absent_transposed_source_gives_zero(self):
        coarse = sparse.CoordSet(torch.tensor([[0, 0, 0]]), 2)
        fine = sparse.CoordSet(torch.tensor([[1, 0, 0], [4, 4, 4]]), 1)
        up = layers.UpConv(2, 2)
        with torch.no_grad():
            up.kernel.copy_(torch.randn(8, 2, 2, generator=self.gen))
        fast_sparse.install()
        out = up(sparse.SparseTensor(coarse, torch.ones(1, 2)), fine).feats
        self.assertTrue(torch.equal(out[1], torch.zeros(2)))
        self.assertTrue(torch.allclose(out[0], torch.ones(2) @ up.kernel[1]))


if __name__ == "__main__":
    unittest.main()
