#!/usr/bin/python3
"""Per-frame segmentation quality of a weights file on packed scenes (make_dataset.py output), through the
PyTorch reference, before any merging: for each frame, the GT instances (> 100 points) found by a kept instance
at IoU >= 0.5 (recall) and the kept instances that match a GT instance (precision).

    /usr/bin/python3 tools/train/frame_quality.py W.safetensors --data build/train_data --seeds 800 [--every 5]
"""
import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "reference"))

from esam_ref import blas  # noqa: E402

blas.use("openblas")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from esam_ref import weights  # noqa: E402
from esam_train import data  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("weights")
    ap.add_argument("--data", required=True)
    ap.add_argument("--seeds", required=True)
    ap.add_argument("--every", type=int, default=5, help="score every n-th frame (all frames run, for the memory)")
    ap.add_argument("--max-frames", type=int, default=0, help="frames per scene (0 = all)")
    a = ap.parse_args()
    torch.set_num_threads(1)
    model = weights.load(a.weights)
    found = total = good = kept = 0
    ious = []
    for scene in data.load_scenes(a.data, [int(s) for s in a.seeds.split(",")]):
        model.reset()
        for i in range(min(len(scene), a.max_frames or len(scene))):
            pts, sp, M, inst, sem = scene.frame(i)
            out = model(pts, sp.astype(np.int32))    # every frame, so the adapters' memory is as at run time
            if i % a.every:
                continue
            ids = [u for u in np.unique(inst) if u > 0 and (inst == u).sum() > 100]
            gt = np.stack([inst == u for u in ids]) if ids else np.zeros((0, len(inst)), bool)
            pred = out["inst_masks"].astype(bool)
            inter = (pred[:, None, :] & gt[None]).sum(2)
            union = (pred[:, None, :] | gt[None]).sum(2)
            iou = inter / np.maximum(union, 1)
            total += len(ids)
            kept += len(pred)
            if len(ids) and len(pred):
                found += int((iou.max(0) >= 0.5).sum())
                good += int((iou.max(1) >= 0.5).sum())
                ious += iou.max(1).tolist()
    print(f"recall@0.5 {found}/{total} = {found / max(1, total):.3f}; precision@0.5 {good}/{kept} = "
          f"{good / max(1, kept):.3f}; mean best IoU of kept {np.mean(ious) if ious else 0:.3f}")


if __name__ == "__main__":
    main()
