"""Packed training scenes (make_dataset.py output) in memory, and seeded sampling of frames and clips."""
import glob
import os
from typing import List

import numpy as np


class Scene:
    def __init__(self, path: str):
        z = np.load(path)
        self.name = os.path.basename(path)
        self.points = z["points"]            # F x N x 6 float32
        self.superpoints = z["superpoints"]  # F x N int32
        self.instance = z["instance"]        # F x N int16
        self.semantic = z["semantic"]        # F x N uint8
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
