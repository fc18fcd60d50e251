"""Packed training scenes (make_dataset.py output) in memory, and seeded sampling of frames and clips."""
import glob
import os
from typing import List

import numpy as np


COVERAGE_CELL = 0.05   # metres: the grid on which an object's seen surface is counted (density-independent)


def _cell_keys(instance: np.ndarray, xyz: np.ndarray) -> np.ndarray:
    """One int64 per (instance id, 5 cm cell) of the points with an instance (id > 0): id in the top 16 bits, each
    cell coordinate offset by 2^15 in 16 bits (rooms of up to +-1.6 km)."""
    m = instance > 0
    c = np.floor(xyz[m] / COVERAGE_CELL).astype(np.int64) + (1 << 15)
    if c.size and (c.min() < 0 or c.max() >= (1 << 16)):
        raise ValueError("points beyond +-1.6 km: outside the coverage grid")
    return np.unique((instance[m].astype(np.int64) << 48) | (c[:, 0] << 32) | (c[:, 1] << 16) | c[:, 2])


class Scene:
    def __init__(self, path: str):
        z = np.load(path)
        self.name = os.path.basename(path)
        self.points = z["points"]            # F x N x 6 float32
        self.superpoints = z["superpoints"]  # F x N int32
        self.instance = z["instance"]        # F x N int16
        self.semantic = z["semantic"]        # F x N uint8
        self._coverage = None                # coverage(): computed at its first call
        if not (self.points.shape[:2] == self.superpoints.shape == self.instance.shape == self.semantic.shape):
            raise ValueError(f"{path}: arrays of different shapes")
        if self.points.dtype != np.float32 or self.points.shape[2] != 6:
            raise ValueError(f"{path}: points must be float32 F x N x 6")

    def __len__(self):
        return self.points.shape[0]

    def instance_counts(self, min_points: int = 100) -> np.ndarray:
        """GT instances with more than `min_points` points in each frame (the evaluator's size floor)."""
        counts = np.zeros(len(self), np.int64)
        for i, inst in enumerate(self.instance):
            _, sizes = np.unique(inst[inst > 0], return_counts=True)
            counts[i] = int((sizes > min_points).sum())
        return counts

    def coverage(self, i: int) -> dict:
        """{instance id: how completely frame i shows it}, for the 'coverage' score target: the instance's 5 cm
        cells seen in frame i over the cells seen in the scene's best frame for it (the frame that shows most of
        its cells), so the best view of every object has 1 and a view of a third of it about 1/3."""
        if self._coverage is None:
            per_frame = []
            best = {}
            for f in range(len(self)):
                ids, n = np.unique(_cell_keys(self.instance[f], self.points[f, :, :3]) >> 48, return_counts=True)
                per_frame.append(dict(zip(ids.tolist(), n.tolist())))
                for u, k in per_frame[-1].items():
                    best[u] = max(best.get(u, 0), k)
            self._coverage = [{u: k / best[u] for u, k in frame.items()} for frame in per_frame]
        return self._coverage[i]

    def frame(self, i: int):
        sp = self.superpoints[i].astype(np.int64)
        return self.points[i], sp, int(sp.max()) + 1, self.instance[i], self.semantic[i]


def load_scenes(folder: str, seeds: List[int]) -> List[Scene]:
    scenes = []
    for s in seeds:
        path = os.path.join(folder, f"{s}.npz")
        if not os.path.exists(path):
            have = sorted(os.path.basename(p) for p in glob.glob(os.path.join(folder, "*.npz")))
            raise SystemExit(f"{path} is missing (make_dataset.py --seeds ...); {folder} has {have[:8]}")
        scenes.append(Scene(path))
    return scenes


FRAME_WEIGHTINGS = ("uniform", "instances")


class FrameSampler:
    """Which scene and start frame a training step uses.

    uniform    a uniformly random scene, then a uniformly random start (the default; two draws from rng).
    instances  single frames only (clip 1): a frame of any scene with probability proportional to its GT
               instance count (instances over 100 points; a frame with none counts as 1, so every frame can
               still be drawn). Frames that show many objects at once, where one mask most easily spans
               several look-alike objects, are drawn more often. One draw from rng.
    """

    def __init__(self, scenes: List[Scene], weighting: str = "uniform"):
        if weighting not in FRAME_WEIGHTINGS:
            raise ValueError(f"unknown frame weighting {weighting!r} ({', '.join(FRAME_WEIGHTINGS)})")
        if not scenes:
            raise ValueError("no training scenes")
        self.scenes, self.weighting = scenes, weighting
        if weighting == "instances":
            w = np.concatenate([np.maximum(s.instance_counts(), 1) for s in scenes]).astype(np.float64)
            self.probability = w / w.sum()
            self.owner = np.concatenate([np.full(len(s), k) for k, s in enumerate(scenes)])
            self.first = np.cumsum([0] + [len(s) for s in scenes])

    def draw(self, rng: np.random.Generator, clip: int):
        """(scene, start) for a sample of `clip` adjacent frames."""
        if self.weighting == "uniform" or clip != 1:
            scene = self.scenes[int(rng.integers(len(self.scenes)))]
            return scene, int(rng.integers(len(scene) - clip + 1))
        g = int(rng.choice(len(self.probability), p=self.probability))
        k = int(self.owner[g])
        return self.scenes[k], g - int(self.first[k])
