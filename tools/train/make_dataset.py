#!/usr/bin/python3
"""Training data for tools/train: `esam synth` scenes (seeded), each run once through `esam run --dump` (the
geometric path: only the dumped network inputs are used), packed to one .npz per scene with exactly the points
and superpoints the C++ pipeline gives the network, plus the per-point ground truth.

    /usr/bin/python3 tools/train/make_dataset.py --esam build/esam --out build/train_data \
        --seeds 100-115 --frames 40 [--masks sam-like]

Per scene SEED.npz: points f32 F x N x 6 (xyz metres, normalised rgb), superpoints i32 F x N, instance i16 F x N
(0 = stuff / nothing), semantic u8 F x N (class ids of gt/classes.json), frames (the frame names), stuff (the
stuff class ids). Scenes already packed with the same settings are kept.
"""
import argparse
import json
import os
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from esam_train.commands import run  # noqa: E402
from esam_train.seeds import parse_seeds  # noqa: E402

import numpy as np


def pack_scene(esam, scene_dir, masks, out_path, seed, frames):
    with tempfile.TemporaryDirectory(prefix="esam_train_") as tmp:
        dump, out = os.path.join(tmp, "dump"), os.path.join(tmp, "run")
        run([esam, "run", scene_dir, "--masks", os.path.join(scene_dir, "masks", masks), "--out", out,
             "--merge", "geometric", "--dump", dump])
        names, pts, sps, inst, sem = [], [], [], [], []
        for d in sorted(os.listdir(dump)):
            meta = json.load(open(os.path.join(dump, d, "meta.json")))
            if meta["skipped"]:
                continue
            f = lambda n: np.load(os.path.join(dump, d, n + ".npy"))
            for need in ("gt_instance", "gt_semantic"):
                if not os.path.exists(os.path.join(dump, d, need + ".npy")):
                    raise SystemExit(f"{scene_dir}: frame {meta['name']} has no per-pixel ground truth ({need})")
            names.append(meta["name"])
            pts.append(f("input_points"))
            sps.append(f("input_superpoints"))
            inst.append(f("gt_instance").astype(np.int16))
            sem.append(f("gt_semantic").astype(np.uint8))
    if len({p.shape[0] for p in pts}) != 1:
        raise SystemExit(f"{scene_dir}: frames have different point counts")
    classes = json.load(open(os.path.join(scene_dir, "gt", "classes.json")))
    tmp_path = out_path + ".tmp.npz"
    np.savez(tmp_path, points=np.stack(pts), superpoints=np.stack(sps), instance=np.stack(inst),
             semantic=np.stack(sem), frames=np.array(names), stuff=np.array(classes["stuff"], dtype=np.int32),
             settings=np.array(json.dumps({"seed": seed, "frames": frames, "masks": masks})))
    os.replace(tmp_path, out_path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--esam", default="build/esam", help="the esam binary")
    ap.add_argument("--out", required=True, help="folder for SEED.npz (and the scenes under scenes/)")
    ap.add_argument("--seeds", required=True, help="e.g. 100-115 or 100,101")
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--masks", default="sam-like", choices=["oracle", "sam-like", "fastsam-like"])
    ap.add_argument("--keep-scenes", action="store_true", help="keep the generated scenes (default: deleted after packing)")
    ap.add_argument("--scenes", default=None, help="folder of existing scenes named sSEED (reused when present)")
    a = ap.parse_args()
    if not os.access(a.esam, os.X_OK):
        raise SystemExit(f"--esam {a.esam}: not an executable (build the project first)")
    os.makedirs(a.out, exist_ok=True)
    seeds = parse_seeds(a.seeds)
    for i, seed in enumerate(seeds):
        out_path = os.path.join(a.out, f"{seed}.npz")
        want = {"seed": seed, "frames": a.frames, "masks": a.masks}
        if os.path.exists(out_path):
            try:
                if json.loads(str(np.load(out_path)["settings"])) == want:
                    print(f"[{i + 1}/{len(seeds)}] seed {seed}: packed already", flush=True)
                    continue
            except Exception:
                pass
        start = time.time()
        scene = os.path.join(a.scenes, f"s{seed}") if a.scenes else os.path.join(a.out, "scenes", f"s{seed}")
        generated = False
        if not os.path.exists(os.path.join(scene, "gt", "scene.json")):
            run([a.esam, "synth", "--out", scene, "--seed", str(seed), "--frames", str(a.frames), "--force"])
            generated = True
        pack_scene(a.esam, scene, a.masks, out_path, seed, a.frames)
        if generated and not a.keep_scenes:
            shutil.rmtree(scene)
        print(f"[{i + 1}/{len(seeds)}] seed {seed}: {time.time() - start:.1f} s", flush=True)


if __name__ == "__main__":
    sys.exit(main())
