#!/usr/bin/python3
"""Writes the weights of a training checkpoint (train.py's OUT/checkpoint.pt) as a project weights file, e.g. to
try a model before its training has finished.

    /usr/bin/python3 tools/train/export.py build/train/small/checkpoint.pt model.safetensors
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "reference"))

import torch  # noqa: E402

from esam_ref import weights as weights_io  # noqa: E402
from esam_ref.config import ModelConfig  # noqa: E402


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    ck = torch.load(sys.argv[1])
    for key in ("model", "config", "state"):
        if key not in ck:
            raise SystemExit(f"{sys.argv[1]}: not a train.py checkpoint (no {key!r})")
    cfg = ModelConfig.from_json(ck["config"])
    weights_io.save(sys.argv[2], cfg, ck["model"])
    print(f"wrote {sys.argv[2]} (stage {ck['state']['stage']}, step {ck['state']['step']})")


if __name__ == "__main__":
    main()
