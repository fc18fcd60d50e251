"""Scene.coverage: how completely each frame shows an object, on the 5 cm grid, relative to its best frame."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402

from esam_train import data  # noqa: E402


class CoverageTest(unittest.TestCase):
    def test_cells_over_the_best_frame(self):
        F, N = 3, 12
        pts = np.zeros((F, N, 6), np.float32)
        inst = np.zeros((F, N), np.int16)
        cell = data.COVERAGE_CELL
        # object 7: frame 0 shows 4 cells (two points in the first, one of them at a negative coordinate),
        # frame 1 shows 2 of them, frame 2 none; object 3: one cell in frames 1 and 2.
        at = lambda i: (np.array([i, -1 - i, 2]) + 0.5) * cell
        for j, c in enumerate([0, 0, 1, 2, 3]):
            pts[0, j, :3], inst[0, j] = at(c), 7
        for j, c in enumerate([2, 3]):
            pts[1, j, :3], inst[1, j] = at(c), 7
        pts[1, 5, :3], inst[1, 5] = at(9), 3
        pts[2, 5, :3], inst[2, 5] = at(9) + 0.01, 3          # the same cell
        pts[2, 6, :3] = at(4)                                  # stuff: never counted
        with tempfile.TemporaryDirectory() as tmp:
            np.savez(os.path.join(tmp, "1.npz"), points=pts, superpoints=np.zeros((F, N), np.int32), instance=inst,
                     semantic=np.zeros((F, N), np.uint8))
            scene = data.load_scenes(tmp, [1])[0]
        self.assertEqual(scene.coverage(0), {7: 1.0})
        self.assertEqual(scene.coverage(1), {3: 1.0, 7: 0.5})
        self.assertEqual(scene.coverage(2), {3: 1.0})

    def test_far_points_are_an_error(self):
        with self.assertRaises(ValueError):
            data._cell_keys(np.array([1], np.int16), np.array([[5000.0, 0, 0]]))


if __name__ == "__main__":
    unittest.main()
