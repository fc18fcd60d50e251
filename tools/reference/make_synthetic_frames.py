#!/usr/bin/python3
"""Writes frames of the synthetic room (floor, two walls, three boxes) as reference inputs.

  /usr/bin/python3 tools/reference/make_synthetic_frames.py --out DIR [--points 20000] [--frames 1] [--seed 7]

DIR/frame_NNNN/input_points.npy (N x 6 float32: xyz metres, normalised rgb) and input_superpoints.npy (int32),
consecutive frames overlapping (a camera sliding along x). For benchmarks and full-size checks.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

from esam_ref import dumps, synthetic  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--points", type=int, default=20000)
    ap.add_argument("--frames", type=int, default=1)
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args(argv)
    frames = synthetic.make_frames(args.seed, args.frames, args.points, window=2.4, shift=0.3, cell=0.5)
    for t, (pts, sp) in enumerate(frames):
        d = dumps.write_frame(args.out, t, {"input_points": pts, "input_superpoints": sp})
        print(f"{d}: {len(pts)} points, {int(sp.max()) + 1} superpoints")
    return 0


if __name__ == "__main__":
    sys.exit(main())
