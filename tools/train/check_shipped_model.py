#!/usr/bin/python3
"""ESAM-VK vs the PyTorch reference for a weights file on fresh `esam synth` frames (the model issue's parity
check, for the shipped model): `esam run --weights W --dump` writes every stage and the exact network inputs, the
reference runs the same inputs through the same weights (adapter memory kept across the frames), and
compare_dumps.py requires every stage within the tolerance and identical instance sets. The reference computes in
float64 (--float64): an fp32 PyTorch run differs from a float64 one by more (up to ~3e-5 on this model's
pooling) than ESAM-VK does (~1e-6), so it would measure PyTorch's rounding, not ours.

    /usr/bin/python3 tools/train/check_shipped_model.py --esam build/esam --weights models/esam-small.safetensors \
        --work build/shipped_parity [--seed 950] [--frames 3] [--tol 1e-5]
"""
import argparse
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REF = os.path.join(HERE, "..", "reference")
sys.path.insert(0, HERE)

from esam_train.commands import run as run_quiet  # noqa: E402


def run(cmd):
    run_quiet(cmd, echo=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--esam", required=True)
    ap.add_argument("--weights", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--seed", type=int, default=950)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--tol", type=float, default=1e-5)
    ap.add_argument("--score-tol", type=float, default=1e-4,
                    help="inst_scores: matrix NMS's 1 / (1 - IoU) amplifies rounding for a candidate nearly covered by "
                         "a better one (seen: 7e-5 relative on one of 20 scores, the others <= 1e-6)")
    a = ap.parse_args()
    if not os.path.exists(a.weights):
        raise SystemExit(f"{a.weights}: no such weights file")
    shutil.rmtree(a.work, ignore_errors=True)
    scene, cpp, ref = (os.path.join(a.work, d) for d in ("scene", "cpp", "ref"))
    run([a.esam, "synth", "--out", scene, "--seed", str(a.seed), "--frames", str(a.frames)])
    run([a.esam, "run", scene, "--masks", os.path.join(scene, "masks", "sam-like"), "--weights", a.weights,
         "--out", os.path.join(a.work, "run"), "--dump", cpp])
    frames = sorted(d for d in os.listdir(cpp) if d.startswith("frame_"))
    run([sys.executable, os.path.join(REF, "run_reference.py"), "--weights", a.weights, "--dump", ref, "--float64",
         "--frames"] + [os.path.join(cpp, f, "input_points.npy") for f in frames] +
        ["--superpoints"] + [os.path.join(cpp, f, "input_superpoints.npy") for f in frames])
    run([sys.executable, os.path.join(REF, "compare_dumps.py"), cpp, ref, "--tol", str(a.tol), "--score-tol",
         str(a.score_tol)])
    print(f"parity: ESAM-VK matches the reference on {len(frames)} frames within {a.tol}")


if __name__ == "__main__":
    main()
