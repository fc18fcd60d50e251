"""A small structured scene (floor, two walls, three boxes; negative coordinates) seen in overlapping frames,
with superpoints from spatial clustering: calibration input for random weights and the golden fixture."""
from typing import List, Tuple

import numpy as np

from .rng import Rng

COLOR_MEAN = np.array([121.87247106275309, 109.73306679373762, 95.614771986258])
COLOR_STD = np.array([72.27912483750035, 70.2937017925937, 68.89837699573124])

# (kind, params, rgb 0-255). Planes: axis-aligned rectangles (fixed axis, value, two ranges).
_SURFACES = [
    ("plane", (2, 0.0, (-1.5, 1.5), (-1.5, 0.5)), (150, 130, 110)),     # floor z = 0
    ("plane", (1, 0.5, (-1.5, 1.5), (0.0, 1.2)), (200, 200, 190)),      # wall y = 0.5
    ("plane", (0, -1.5, (-1.5, 0.5), (0.0, 1.2)), (180, 190, 200)),     # wall x = -1.5
    ("box", ((-0.7, -0.6, 0.25), (0.5, 0.4, 0.5)), (200, 60, 50)),
    ("box", ((0.6, -0.8, 0.2), (0.4, 0.45, 0.4)), (60, 170, 70)),
    ("box", ((0.05, 0.1, 0.45), (0.3, 0.3, 0.9)), (50, 80, 200)),
]


def _plane_points(rng: Rng, axis: int, value: float, r1, r2, n: int) -> np.ndarray:
    u = rng.uniform((n,), *r1)
    v = rng.uniform((n,), *r2)
    others = [a for a in range(3) if a != axis]
    p = np.zeros((n, 3))
    p[:, axis] = value
    p[:, others[0]], p[:, others[1]] = u, v
    return p


def _box_points(rng: Rng, centre, size, n: int) -> np.ndarray:
    """Points on the five visible faces (no bottom) of an axis-aligned box, by area."""
    c, s = np.array(centre), np.array(size)
    faces = []
    for axis in range(3):
        for side in (-1, 1):
            if axis == 2 and side == -1:
                continue
            others = [a for a in range(3) if a != axis]
            faces.append((axis, c[axis] + side * s[axis] / 2, others, s[others[0]] * s[others[1]]))
    areas = np.array([f[3] for f in faces])
    counts = np.floor(n * areas / areas.sum()).astype(int)
    counts[0] += n - counts.sum()
    pts = []
    for (axis, value, others, _), k in zip(faces, counts):
        r1 = (c[others[0]] - s[others[0]] / 2, c[others[0]] + s[others[0]] / 2)
        r2 = (c[others[1]] - s[others[1]] / 2, c[others[1]] + s[others[1]] / 2)
        pts.append(_plane_points(rng, axis, value, r1, r2, int(k)))
    return np.concatenate(pts)


def scene_pool(rng: Rng, n_total: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense surface samples: xyz (float64), rgb 0-255, surface id."""
    per = n_total // len(_SURFACES)
    xyz, rgb, sid = [], [], []
    for i, (kind, params, colour) in enumerate(_SURFACES):
        p = _plane_points(rng, params[0], params[1], params[2], params[3], per) if kind == "plane" \
            else _box_points(rng, params[0], params[1], per)
        xyz.append(p)
        rgb.append(np.clip(np.array(colour)[None] + rng.normal((per, 3), 12.0), 0, 255))
        sid.append(np.full(per, i))
    return np.concatenate(xyz), np.concatenate(rgb), np.concatenate(sid)


def cluster_superpoints(xyz: np.ndarray, sid: np.ndarray, cell: float) -> np.ndarray:
    """Superpoint = (surface, grid cell) cluster; ids contiguous in first-occurrence order. The grid origin is
    offset so that no axis-aligned surface of the scene lies on a cell boundary (noise would split it)."""
    cells = np.floor((xyz + 0.123 * cell) / cell).astype(np.int64)
    keys = np.concatenate([sid[:, None], cells], axis=1)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[inverse.reshape(-1)]


def make_frames(seed: int, num_frames: int, points_per_frame: int, window: float = 1.8, shift: float = 0.6,
                cell: float = 0.6, noise: float = 0.003, scale: float = 1.0) -> List[Tuple[np.ndarray, np.ndarray]]:
    """Frames (N x 6 float32 xyz + normalised rgb, int32 superpoints) of the scene scaled by `scale`; frame t
    sees x in [x0 + t*shift, x0 + t*shift + window], x0 = -1.6 * scale (window, shift, cell in scaled metres).
    Point 0 of every frame is its own single-point superpoint."""
    rng = Rng(seed)
    xyz, rgb, sid = scene_pool(rng, max(60000, 8 * points_per_frame))
    xyz = xyz * scale
    frames = []
    for t in range(num_frames):
        x0 = -1.6 * scale + t * shift
        inside = np.nonzero((xyz[:, 0] >= x0) & (xyz[:, 0] <= x0 + window))[0]
        if len(inside) < points_per_frame:
            raise ValueError("synthetic scene window holds too few points")
        pick = inside[rng.permutation(len(inside))[:points_per_frame]]
        p = xyz[pick] + rng.normal((points_per_frame, 3), noise)
        c = (rgb[pick] - COLOR_MEAN) / COLOR_STD
        sp = cluster_superpoints(p, sid[pick], cell)
        sp[0] = sp.max() + 1                                # a single-point superpoint
        _, sp = np.unique(sp, return_inverse=True)          # contiguous again
        frames.append((np.concatenate([p, c], axis=1).astype(np.float32), sp.astype(np.int32)))
    return frames
