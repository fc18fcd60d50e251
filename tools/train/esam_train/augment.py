"""Training-time augmentation of a frame's points (train.py --augment).

OneFormer3D and ESAM train on ScanNet with flips, rotations about the gravity axis and scaling. Here the
transforms are restricted to those that keep a synthetic room's walls axis-aligned, as every test scene's are:
a quarter turn about z (k * 90 degrees), a mirror of x, a uniform scale, and a shift of the voxel grid by less
than one voxel (so the same surface voxelises differently). z stays up, so heights keep their meaning.

One transform is drawn per training sample (a frame in stage 1, a whole clip in stage 2), so every frame of a
clip, and the adapters' memory across them, sees one consistent world. The targets (masks, boxes) are computed
from the transformed points, so they follow it. Colours are not touched.
"""
import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Transform:
    matrix: np.ndarray   # 3 x 3: rotation * mirror * scale
    shift: np.ndarray    # 3: metres, applied after the matrix

    def apply(self, points: np.ndarray) -> np.ndarray:
        """points N x 6 (xyz, rgb) float32 -> a transformed copy."""
        out = points.copy()
        out[:, :3] = (points[:, :3].astype(np.float64) @ self.matrix.T + self.shift).astype(np.float32)
        return out


SCALE_RANGE = (0.9, 1.1)


def random_transform(rng: np.random.Generator, voxel_size: float) -> Transform:
    quarter_turns = int(rng.integers(4))
    mirror = bool(rng.integers(2))
    scale = float(rng.uniform(*SCALE_RANGE))
    shift = rng.uniform(0.0, voxel_size, size=3)
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][quarter_turns]   # exact cos / sin of k * 90 degrees
    rotation = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], np.float64)
    flip = np.diag([-1.0 if mirror else 1.0, 1.0, 1.0])
    return Transform(rotation @ flip * scale, shift)
