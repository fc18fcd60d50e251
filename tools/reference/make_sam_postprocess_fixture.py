#!/usr/bin/python3
"""Writes tests/fixtures/sam_postprocess/: SAM's mask post-processing computed by PyTorch, for the C++
upsampling and stability-score tests (tests/test_sam_mask_generator.cpp).

low_res.npy    [3, L, L] f32  smooth mask-like logits (a blob per output, plus a little noise)
upsampled.npy  [3, H, W] f32  F.interpolate(bilinear, align_corners=False) to S×S, crop to the
                              un-padded size floor(H·S/max(H,W) + 0.5) × (same for W), interpolate to H×W
stability.npy  [3]       f32  stability score of the upsampled logits (threshold 0, offset 1), as SAM
                              computes it at full resolution
meta.json                     L, S, H, W and the cropped size
Run with Debian's PyTorch: /usr/bin/python3 tools/reference/make_sam_postprocess_fixture.py
"""
import json
import os
import sys

import numpy as np
import torch
import torch.nn.functional as F

L, S, H, W = 16, 64, 37, 50


def resized_size(h, w, s):
    scale = s / max(h, w)
    return int(h * scale + 0.5), int(w * scale + 0.5)


def main(out_dir):
    rng = np.random.default_rng(20240611)
    hh, ww = resized_size(H, W, S)
    # The un-padded part of the low-res frame: rows/cols below hh·L/S, ww·L/S.
    vy, vx = hh * L / S, ww * L / S
    yy, xx = np.meshgrid(np.arange(L) + 0.5, np.arange(L) + 0.5, indexing="ij")
    logits = []
    for k, (cy, cx, r) in enumerate([(0.45, 0.4, 0.22), (0.5, 0.55, 0.3), (0.6, 0.45, 0.12)]):
        d = np.hypot((yy - cy * vy) / vy, (xx - cx * vx) / vx)
        logits.append(12.0 * (r - d) / r + rng.normal(0, 0.4, size=(L, L)))
    low = torch.tensor(np.stack(logits), dtype=torch.float32)[None]
    up = F.interpolate(low, (S, S), mode="bilinear", align_corners=False)
    up = up[..., :hh, :ww]
    up = F.interpolate(up, (H, W), mode="bilinear", align_corners=False)[0]
    inter = (up > 1.0).sum((-1, -2)).float()
    union = (up > -1.0).sum((-1, -2)).float()
    os.makedirs(out_dir, exist_ok=True)
    np.save(os.path.join(out_dir, "low_res.npy"), low[0].numpy().astype(np.float32))
    np.save(os.path.join(out_dir, "upsampled.npy"), up.numpy().astype(np.float32))
    np.save(os.path.join(out_dir, "stability.npy"), (inter / union).numpy().astype(np.float32))
    with open(os.path.join(out_dir, "meta.json"), "w") as f:
        json.dump({"L": L, "S": S, "H": H, "W": W, "resized_h": hh, "resized_w": ww}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "..", "tests", "fixtures", "sam_postprocess"))
