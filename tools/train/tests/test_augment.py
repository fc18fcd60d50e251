"""The training augmentation: axis-preserving, z kept up, colours kept, seeded, and the targets follow it."""
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402

from esam_train import augment  # noqa: E402
from esam_train.targets import frame_targets  # noqa: E402


def random_points(rng, n=200):
    pts = np.empty((n, 6), np.float32)
    pts[:, :3] = rng.uniform(-3, 3, size=(n, 3))
    pts[:, 3:] = rng.uniform(-1, 1, size=(n, 3))
    return pts


class AugmentTest(unittest.TestCase):
    def test_axis_preserving_and_z_up(self):
        rng = np.random.default_rng(3)
        seen = set()
        for _ in range(64):
            t = augment.random_transform(rng, 0.02)
            scale = abs(np.linalg.det(t.matrix)) ** (1 / 3)
            self.assertTrue(augment.SCALE_RANGE[0] <= scale <= augment.SCALE_RANGE[1])
            signed = np.round(t.matrix / scale).astype(int)
            np.testing.assert_allclose(t.matrix, signed * scale, atol=1e-12)   # a signed permutation, scaled
            self.assertEqual(signed[2].tolist(), [0, 0, 1])                      # z stays up
            self.assertTrue(np.all((t.shift >= 0) & (t.shift < 0.02)))
            seen.add(signed.tobytes())
        self.assertEqual(len(seen), 8)   # every quarter turn, with and without the mirror

    def test_points_and_targets_follow(self):
        rng = np.random.default_rng(5)
        pts = random_points(rng)
        sp = rng.integers(0, 10, size=len(pts))
        inst = (sp % 4).astype(np.int16)
        sem = (inst + 1).astype(np.uint8)
        t = augment.random_transform(np.random.default_rng(11), 0.02)
        moved = t.apply(pts)
        np.testing.assert_array_equal(moved[:, 3:], pts[:, 3:])
        want = (pts[:, :3].astype(np.float64) @ t.matrix.T + t.shift).astype(np.float32)
        np.testing.assert_array_equal(moved[:, :3], want)
        a, b = frame_targets(pts[:, :3], sp, inst, sem, 10), frame_targets(moved[:, :3], sp, inst, sem, 10)
        self.assertEqual(a.sp_masks.tolist(), b.sp_masks.tolist())
        for box_a, box_b in zip(a.boxes.numpy(), b.boxes.numpy()):   # the box of the moved points = moved box
            corners = np.array([[x, y, z] for x in box_a[[0, 3]] for y in box_a[[1, 4]] for z in box_a[[2, 5]]])
            c = corners @ t.matrix.T + t.shift
            np.testing.assert_allclose(box_b, np.concatenate([c.min(0), c.max(0)]), atol=1e-5)

    def test_seeded(self):
        a = augment.random_transform(np.random.default_rng(7), 0.02)
        b = augment.random_transform(np.random.default_rng(7), 0.02)
        np.testing.assert_array_equal(a.matrix, b.matrix)
        np.testing.assert_array_equal(a.shift, b.shift)


if __name__ == "__main__":
    unittest.main()
