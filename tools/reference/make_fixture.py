#!/usr/bin/python3
"""Regenerates the golden fixture tests/fixtures/model_tiny/ bit-identically.

  /usr/bin/python3 tools/reference/make_fixture.py [--out tests/fixtures/model_tiny]

Tiny-preset random weights, 3 overlapping frames of one small structured scene and every stage dump of the
reference. The fixture must exercise the interesting paths and sit away from decision boundaries (so an fp32
re-implementation cannot flip a decision by rounding); candidate scene seeds are tried in a fixed order until
every check below passes, and the checks are printed. Runs on one thread with the netlib reference BLAS
(libblas3), whose results do not depend on the CPU.
"""
import argparse
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from esam_ref import blas  # noqa: E402

if __name__ == "__main__" and not blas.use("reference"):
    print("warning: the netlib reference BLAS (libblas3) is not installed; the output may differ in the last "
          "bits from the committed fixture", file=sys.stderr)

import numpy as np  # noqa: E402
import torch  # noqa: E402

from esam_ref import config, decoder, dumps, random_init, synthetic, weights  # noqa: E402
from esam_ref.model import ESAM  # noqa: E402

NUM_FRAMES, POINTS = 3, 2000
MARGIN = 3e-6          # distance every thresholded quantity keeps from its threshold
SCORE_MARGIN = 1e-4
MAX_BYTES = 3_000_000


def weights_bytes(model: ESAM) -> int:
    return sum(v.numel() * v.element_size() for v in model.state_dict().values()) + 40_000  # + header


def boundary_report(model: ESAM, frame, d) -> dict:
    """Smallest distances to every decision boundary of this frame, and the coverage facts."""
    cfg = model.cfg
    sp = torch.from_numpy(frame[1].astype(np.int64))
    M = int(sp.max()) + 1
    w = torch.from_numpy(d["gap_weights"])
    r = {}
    logit_margin, pooled_margin = np.inf, np.inf
    for level in range(cfg.num_decoder_layers):
        L = torch.from_numpy(d[f"mask_logits_{level}"])
        logit_margin = min(logit_margin, float(L.abs().min()))
        if cfg.mask_pred_mode[level] == "P":
            blocked = decoder.unblock_full_rows(torch.sigmoid(L) < 0.5)
            score = decoder.segment_mean((blocked.float() * w[None]).t(), sp, M).t()
            rowmin = score.min(dim=1, keepdim=True).values
            others = score[score != rowmin]
            pooled_margin = min(pooled_margin, float((score - 0.5).abs().min()))
            if others.numel():  # an entry just above its row minimum would flip the minimum rule
                gaps = (score - rowmin)[score != rowmin]
                pooled_margin = min(pooled_margin, float(gaps.min()))
    r["attention_logit_margin"] = logit_margin
    r["pooled_mask_margin"] = pooled_margin
    L3 = torch.from_numpy(d[f"mask_logits_{cfg.num_decoder_layers}"])
    probs = torch.softmax(torch.from_numpy(d["cls_logits"]), 1)[:, 0]
    order = torch.sort(probs, descending=True, stable=True).values
    r["topk_gap"] = float(order[cfg.topk_insts - 1] - order[cfg.topk_insts]) if len(order) > cfg.topk_insts else np.inf
    top = torch.sort(probs, descending=True, stable=True).indices[:cfg.topk_insts]
    P = torch.sigmoid(L3[top])
    r["mask_logit_margin"] = float(L3[top].abs().min())
    r["mask_threshold_margin"] = float((P - cfg.sp_score_thr).abs().min())
    return r


def check_frame(model: ESAM, frame, d, stats_no_memory) -> list:
    """The coverage requirements; returns the failures."""
    cfg, s = model.cfg, d["stats"]
    fails = []
    if len(d["inst_scores"]) < 2:
        fails.append(f"only {len(d['inst_scores'])} instances kept")
    for level in range(cfg.num_decoder_layers + 1):
        L = d[f"mask_logits_{level}"]
        if not ((L > 0).any() and (L < 0).any()):
            fails.append(f"mask logits level {level} all one sign")
    for a in s["attention"]:
        if not 0 < a["blocked"] < a["entries"]:
            fails.append(f"attention level {a['level']} blocks {a['blocked']} of {a['entries']}")
    counts = np.bincount(frame[1])
    if not (10 <= len(counts) <= 60 and (counts == 1).any()):
        fails.append(f"{len(counts)} superpoints, single-point ones: {(counts == 1).sum()}")
    r = boundary_report(model, frame, d)
    for key in ("attention_logit_margin", "pooled_mask_margin", "topk_gap", "mask_logit_margin", "mask_threshold_margin"):
        if r[key] < MARGIN:
            fails.append(f"{key} {r[key]:.2e} < {MARGIN}")
    scores = d["inst_scores"]
    # (kept scores must clear the threshold; all NMS candidates are compared in the stats)
    if len(scores) and float(scores.min()) - cfg.inst_score_thr < SCORE_MARGIN:
        fails.append(f"a kept score {scores.min():.6f} is within {SCORE_MARGIN} of the threshold")
    if stats_no_memory is not None:
        diff = max(float(np.abs(d[f"level{i}_adapted"] - stats_no_memory[f"level{i}_adapted"]).max()) for i in range(4))
        if diff < 1e-3:
            fails.append("the adapter memory does not change the adapted features")
    d["stats"]["boundary_margins"] = r
    return fails


def scene_frames(seed: int, count: int):
    return synthetic.make_frames(seed, count, POINTS, window=0.36, shift=0.11, cell=0.32, scale=0.2)


def generate(weight_seed: int, scene_seed: int):
    torch.set_num_threads(1)
    cfg = config.preset("tiny")
    # Calibrated on another view of the same kind of scene (a different seed), as weights would be.
    model = random_init.random_model(cfg, weight_seed, scene_frames(scene_seed + 1000, NUM_FRAMES))
    frames = scene_frames(scene_seed, NUM_FRAMES)
    fresh = ESAM(cfg, reset_every_frame=True)
    fresh.load_state_dict(model.state_dict())
    model.reset()
    results, fails = [], []
    for t, frame in enumerate(frames):
        d = model(*frame)
        alone = fresh(*frame) if t > 0 else None
        f = check_frame(model, frame, d, alone)
        fails += [f"frame {t}: {x}" for x in f]
        results.append(d)
    if sum(a["rows_fully_blocked_before_unblock"] for d in results for a in d["stats"]["attention"]) == 0:
        fails.append("no row fully blocked before the unblock rule in any frame")
    size = weights_bytes(model) + sum(a.nbytes + 128 for d in results for k, a in d.items() if k != "stats") \
        + sum(f[0].nbytes + f[1].nbytes + 256 for f in frames)
    if size > MAX_BYTES:
        fails.append(f"fixture would take {size} bytes > {MAX_BYTES}")
    if (frames[0][0][:, :3] >= 0).all():
        fails.append("no negative coordinates")
    return model, cfg, frames, results, fails


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("--out", default=os.path.join(root, "tests", "fixtures", "model_tiny"))
    args = ap.parse_args(argv)
    for attempt in range(12):
        weight_seed, scene_seed = 1 + attempt, 100 + attempt
        model, cfg, frames, results, fails = generate(weight_seed, scene_seed)
        if not fails:
            break
        print(f"seeds (weights {weight_seed}, scene {scene_seed}) rejected: {'; '.join(fails)}")
    else:
        print("error: no candidate scene seed passed the fixture checks", file=sys.stderr)
        return 1
    if os.path.isdir(args.out):
        shutil.rmtree(args.out)
    os.makedirs(args.out)
    weights.save(os.path.join(args.out, "weights.safetensors"), cfg, model.state_dict())
    for t, (frame, d) in enumerate(zip(frames, results)):
        d["input_points"], d["input_superpoints"] = frame[0], frame[1]
        d["stats"]["scene_seed"], d["stats"]["weight_seed"] = scene_seed, weight_seed
        path = dumps.write_frame(args.out, t, d)
        s = d["stats"]
        att = ", ".join(f"L{a['level']} {a['blocked']}/{a['entries']} blocked, "
                        f"{a['rows_fully_blocked_before_unblock']} full rows" for a in s["attention"])
        print(f"{path}: {s['num_points']} points, {s['num_voxels']} voxels, {s['num_superpoints']} superpoints, "
              f"{len(d['inst_scores'])} instances {np.round(d['inst_scores'], 4).tolist()}; {att}")
        print("   margins: " + ", ".join(f"{k} {v:.2e}" for k, v in s["boundary_margins"].items()))
    total = sum(os.path.getsize(os.path.join(dp, f)) for dp, _, fs in os.walk(args.out) for f in fs)
    print(f"{args.out}: scene seed {scene_seed}, {total / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
