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
