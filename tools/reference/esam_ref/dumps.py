"""Writing and reading per-frame stage dumps: DIR/frame_NNNN/<name>.npy (+ stats.json)."""
import json
import os
from typing import Dict

import numpy as np


def frame_dir(root: str, t: int) -> str:
    return os.path.join(root, f"frame_{t:04d}")


def write_frame(root: str, t: int, dumps: Dict[str, object]) -> str:
    d = frame_dir(root, t)
    os.makedirs(d, exist_ok=True)
    for name, value in dumps.items():
        if name == "stats":
            with open(os.path.join(d, "stats.json"), "w") as f:
                json.dump(value, f, indent=1, sort_keys=True)
            continue
        arr = np.ascontiguousarray(value)
        if arr.dtype not in (np.float32, np.float64, np.int32, np.uint8):  # float64: run_reference.py --float64
            raise ValueError(f"dump {name}: unexpected dtype {arr.dtype}")
        np.save(os.path.join(d, name + ".npy"), arr)
    return d


def read_frame(path: str) -> Dict[str, np.ndarray]:
    return {f[:-4]: np.load(os.path.join(path, f)) for f in sorted(os.listdir(path)) if f.endswith(".npy")}
