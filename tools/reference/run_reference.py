#!/usr/bin/python3
"""Runs the PyTorch reference over consecutive frames (adapter memory kept) and dumps every stage.

  /usr/bin/python3 tools/reference/run_reference.py --weights W.safetensors \
      --frames F0.npy F1.npy ... --superpoints S0.npy S1.npy ... --dump DIR [--reset-every-frame]

Frames: N x 6 float32 (xyz metres, normalised rgb); superpoints: N int32/int64 contiguous ids.
Writes DIR/frame_NNNN/<stage>.npy (see tools/reference/README.md) and stats.json.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from esam_ref import dumps, weights  # noqa: E402


def load_npy(path: str) -> np.ndarray:
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError) as e:
        raise ValueError(f"{path}: cannot read as .npy: {e}") from None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", required=True)
    ap.add_argument("--frames", nargs="+", required=True)
    ap.add_argument("--superpoints", nargs="+", required=True)
    ap.add_argument("--dump", required=True)
    ap.add_argument("--reset-every-frame", action="store_true", help="the stream demo's memory behaviour")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--float64", action="store_true",
                    help="compute every feature in float64 (an oracle for judging fp32 implementations; dumps are float64)")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    try:
        if len(args.frames) != len(args.superpoints):
            raise ValueError(f"{len(args.frames)} frame files but {len(args.superpoints)} superpoint files")
        model = weights.load(args.weights, reset_every_frame=args.reset_every_frame)
        if args.float64:
            model.use_float64()
        model.reset()
        for t, (fp, sp) in enumerate(zip(args.frames, args.superpoints)):
            out = model(load_npy(fp), load_npy(sp), where=f"{fp} / {sp}")
            d = dumps.write_frame(args.dump, t, out)
            s = out["stats"]
            print(f"{d}: {s['num_points']} points, {s['num_voxels']} voxels, {s['num_superpoints']} superpoints, "
                  f"{len(out['inst_scores'])} instances")
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
