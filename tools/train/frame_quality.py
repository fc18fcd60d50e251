#!/usr/bin/python3
"""Per-frame segmentation quality of a weights file on packed scenes (make_dataset.py output), through the
PyTorch reference, before any merging: for each frame, the GT instances (> 100 points) found by a kept instance
at IoU >= 0.5 (recall) and the kept instances that match a GT instance (precision).

With --breakdown it also says where the GT instances the kept ones miss are lost, as recall@0.5 of:
  superpoint bound  each superpoint given to the GT instance covering most of it: the best any union of
                    whole superpoints can do (the last level's masks are such unions in the SP presets);
  any query         every query's binary mask (sigmoid > the mask threshold), before top-k and scoring;
  top-k             the top-k queries by class score, before rescoring, NMS and the score threshold;
  kept              the instances post-processing keeps (the first line);
each also split by the GT instance's size in the frame.

    /usr/bin/python3 tools/train/frame_quality.py W.safetensors --data build/train_data --seeds 800 [--every 5]
"""
import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "reference"))

from esam_ref import blas  # noqa: E402

if __name__ == "__main__":
    blas.use("openblas")   # re-executes the script; not when a test imports this module

import numpy as np  # noqa: E402
import torch  # noqa: E402

from esam_ref import postprocess, weights  # noqa: E402
from esam_train import data  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("weights")
    ap.add_argument("--data", required=True)
    ap.add_argument("--seeds", required=True)
    ap.add_argument("--every", type=int, default=5, help="score every n-th frame (all frames run, for the memory)")
    ap.add_argument("--max-frames", type=int, default=0, help="frames per scene (0 = all)")
    ap.add_argument("--breakdown", action="store_true", help="also the recall of the stages before the kept set")
    a = ap.parse_args()
    torch.set_num_threads(1)
    model = weights.load(a.weights)
    found = total = good = kept = 0
    ious = []
    stages = ("superpoint bound", "any query", "top-k", "kept")
    by_size = {name: np.zeros((2, len(SIZE_BINS)), np.int64) for name in stages}   # [found, total] per size bin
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
            iou = iou_matrix(pred, gt)
            total += len(ids)
            kept += len(pred)
            if len(ids) and len(pred):
                found += int((iou.max(0) >= 0.5).sum())
                good += int((iou.max(1) >= 0.5).sum())
                ious += iou.max(1).tolist()
            if a.breakdown and len(ids):
                size_bin = np.searchsorted(SIZE_BINS, gt.sum(1), side="right") - 1
                hits = {name: matched(masks, gt) for name, masks in stage_masks(model, out, sp, inst, ids).items()}
                hits["kept"] = iou.max(0) >= 0.5 if len(pred) else np.zeros(len(ids), bool)
                for name in stages:
                    np.add.at(by_size[name][0], size_bin, hits[name])
                    np.add.at(by_size[name][1], size_bin, 1)
    print(f"recall@0.5 {found}/{total} = {found / max(1, total):.3f}; precision@0.5 {good}/{kept} = "
          f"{good / max(1, kept):.3f}; mean best IoU of kept {np.mean(ious) if ious else 0:.3f}")
    if a.breakdown:
        bins = [f"{lo}-{hi - 1}" for lo, hi in zip(SIZE_BINS[:-1], SIZE_BINS[1:])] + [f">={SIZE_BINS[-1]}"]
        print(f"  {'recall@0.5':16s} {'all':>12s} " + " ".join(f"{b + ' pts':>12s}" for b in bins))
        for name in stages:
            f, t = by_size[name]
            cells = [f"{f.sum()}/{t.sum()}"] + [f"{x}/{y}" for x, y in zip(f, t)]
            print(f"  {name:16s} " + " ".join(f"{c:>12s}" for c in cells))


# GT instance size bins (points in the frame) of the breakdown; the first starts at the evaluator's floor.
SIZE_BINS = np.array([101, 500, 1500, 5000])


def iou_matrix(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """IoU of every row of pred (bool, P x N) with every row of gt (bool, G x N), P x G; exact counts."""
    inter = pred.astype(np.int64) @ gt.astype(np.int64).T
    union = pred.sum(1)[:, None] + gt.sum(1)[None, :] - inter
    return inter / np.maximum(union, 1)


def matched(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """For each GT row (bool, G x N): is it matched by some row of pred (bool, P x N) at IoU >= 0.5?"""
    if not len(pred) or not len(gt):
        return np.zeros(len(gt), bool)
    return iou_matrix(pred, gt).max(0) >= 0.5


def recall_count(pred: np.ndarray, gt: np.ndarray) -> int:
    """How many GT rows `matched` finds."""
    return int(matched(pred, gt).sum())


def stage_masks(model, out, sp, inst, ids):
    """The candidate masks at each stage before the kept set (see the module docstring)."""
    cfg = model.cfg
    M = int(sp.max()) + 1
    # Superpoint bound: majority GT instance of each superpoint (0 = background wins too).
    counts = np.zeros((M, int(inst.max()) + 1), np.int64)
    np.add.at(counts, (sp, inst.astype(np.int64)), 1)
    owner = counts.argmax(1)
    bound = np.stack([owner[sp] == u for u in ids])
    logits = out[f"mask_logits_{cfg.num_decoder_layers}"]
    if cfg.mask_pred_mode[-1] == "SP":
        logits = logits[:, sp]
    binary = 1.0 / (1.0 + np.exp(-logits.astype(np.float64))) > cfg.sp_score_thr
    query, _, _ = postprocess.top_candidates(cfg, torch.from_numpy(out["cls_logits"]))
    return {"superpoint bound": bound, "any query": binary, "top-k": binary[query.numpy()]}


if __name__ == "__main__":
    main()
