#!/usr/bin/python3
"""Train a small ESAM-family model on `esam synth` scenes (packed by make_dataset.py), CPU PyTorch.

Recipe (paper §3.3, §4.1): stage 1 single-view (no memory adapters, no box / contrastive losses), then stage 2
on clips of adjacent frames with the adapters and every loss. Queries are a random half of the superpoints.

    /usr/bin/python3 tools/train/train.py --data build/train_data --train-seeds 100-139 --val-seeds 800 \
        --out build/train/small --steps1 2000 --steps2 600 [--threads 2] [--resume]

The run folder gets log.jsonl (one line per logged step: stage, step, losses, seconds), checkpoint.pt (every
--checkpoint-every steps and at each stage end; --resume continues from it), and at the end weights.safetensors
in the project's format (tools/reference/esam_ref/weights.py), the file `esam run --weights` reads.
--init W.safetensors starts from a trained file with the same parameters (the same preset and pooling, or a preset
that differs only in mask_pred_mode, e.g. small -> small-sp; fine-tuning: fresh optimizer and schedule) instead of
random weights.
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "reference"))

from esam_ref import blas  # noqa: E402

blas.use("openblas")  # re-executes with OpenBLAS when it is installed (netlib BLAS is ~10x slower)

from esam_ref import weights as weights_io  # noqa: E402
from esam_ref.config import ModelConfig  # noqa: E402
from esam_ref.model import ESAM  # noqa: E402
from esam_train import augment, data, fast_sparse, losses  # noqa: E402
from esam_train.forward import detach_memory, frame_forward  # noqa: E402
from esam_train.presets import PRESETS, make_config  # noqa: E402
from esam_train.seeds import parse_seeds  # noqa: E402
from esam_train.targets import frame_targets  # noqa: E402

QUERY_FRACTION = 0.5   # ESAM's query_thr: the share of superpoints used as queries in training
WARMUP_STEPS = 50      # linear warm-up of stage 1, and of stage 2 unless --warmup2 says otherwise


def init_weights(model: ESAM, seed: int) -> None:
    """Fan-in scaled kernels. Residual branches of the decoder (attention out_proj, FFN output) start at zero so the
    queries begin as distinct as their superpoints (otherwise the unmasked first attention averages them into one
    and training collapses to identical queries), and the adapters' convert BN starts at zero scale so stage 2
    begins as stage 1 ended."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for name, p in model.named_parameters():
            if name.endswith(".kernel"):
                fan_in = p.shape[0] if p.dim() == 2 else p.shape[0] * p.shape[1]
                p.copy_(torch.randn(p.shape, generator=g) * math.sqrt(2.0 / fan_in))
            elif name.endswith("in_proj_weight") or (name.endswith(".weight") and p.dim() == 2):
                p.copy_(torch.randn(p.shape, generator=g) * math.sqrt(1.0 / p.shape[1]))
            elif "bias" in name:
                p.zero_()
        dec = model.decoder
        for layer in list(dec.cross_attn_layers) + list(dec.self_attn_layers):
            layer.attn.out_proj.weight.zero_()
        for layer in dec.ffn_layers:
            layer.net[3].weight.zero_()
        if model.cfg.memory:
            for conv in model.memory.conv_convert:
                conv[1].bn.weight.zero_()


def sample_queries(M: int, rng: np.random.Generator) -> torch.Tensor:
    n = max(1, int(round(QUERY_FRACTION * M)))
    return torch.from_numpy(np.sort(rng.choice(M, size=n, replace=False)))


SCORE_TARGETS = ("object", "coverage", "iou-coverage")


def object_targets(scene, i, t, score_target):
    """None for ESAM's hard object target; for 'coverage' and 'iou-coverage', each instance's Scene.coverage in
    frame i (iou-coverage also multiplies by each query's mask IoU, in losses.frame_loss)."""
    if score_target == "object":
        return None
    cov = scene.coverage(i)
    return torch.tensor([cov.get(int(u), 0.0) for u in t.instances], dtype=torch.float32)


def run_frame(model, scene, i, rng, use_memory, use_box, modes, transform=None, score_target="object"):
    pts, sp, M, inst, sem = scene.frame(i)
    if transform is not None:
        pts = transform.apply(pts)
    t = frame_targets(pts[:, :3], sp, inst, sem, M)
    q = sample_queries(M, rng)
    out = frame_forward(model, torch.from_numpy(pts), torch.from_numpy(sp), M, use_memory, q)
    return out, t, q, losses.frame_loss(out, t, q, modes, use_box, object_targets(scene, i, t, score_target),
                                        mask_iou_target=score_target == "iou-coverage")


def clip_loss(model, scene, start, length, rng, stage, stage1_box=False, transform=None, score_target="object"):
    """Stage 1: one frame, no memory (with stage1_box, and the box term). Stage 2: `length` adjacent frames with
    memory, box and contrastive terms. `transform` (augment.Transform) moves every frame of the sample alike."""
    modes = model.cfg.mask_pred_mode
    if stage == 1:
        out, _, _, parts = run_frame(model, scene, start, rng, False, stage1_box and model.cfg.box_head, modes,
                                     transform, score_target)
        logged = {k: float(v) for k, v in parts.items()}
        logged["query_spread"] = float(out["queries"].detach().std(dim=0, unbiased=False).mean())  # ~0: collapsed queries
        return sum(parts.values()), logged
    model.reset()
    total, logged, prev = 0, {}, None
    for i in range(start, start + length):
        out, t, q, parts = run_frame(model, scene, i, rng, True, model.cfg.box_head, modes, transform, score_target)
        detach_memory(model)
        feats = losses.instance_features(out, t, q) if model.cfg.merge_head else None
        if prev is not None:
            for a, b in ((prev, feats), (feats, prev)):
                c = losses.contrastive_loss(a, b)
                if c is not None:
                    parts["cont"] = parts.get("cont", 0) + c
        prev = feats
        total = total + sum(parts.values())
        for k, v in parts.items():
            logged[k] = logged.get(k, 0.0) + float(v) / length
        logged["query_spread"] = logged.get("query_spread", 0.0) + float(out["queries"].detach().std(dim=0, unbiased=False).mean()) / length
    model.reset()
    return total / length, logged


STAGE2_TRAIN = ("all", "merge-head")


def set_trainable(model, stage, stage2_train):
    """Stage 1 and stage 2 'all' train every parameter; stage 2 'merge-head' only the merge head's, and keeps
    every other module in eval mode, so that no BatchNorm running statistic moves either."""
    everything = stage == 1 or stage2_train == "all"
    for name, p in model.named_parameters():
        p.requires_grad_(everything or name.startswith("merge_head."))
    model.train(everything)
    if not everything:
        model.merge_head.train()


def lr_at(step, steps, base, warmup):
    if step < warmup:
        return base * (step + 1) / warmup
    return base * 0.5 * (1 + math.cos(math.pi * min(1.0, (step - warmup) / max(1, steps - warmup))))


@torch.no_grad()
def validate(model, scenes, stage, clip, stage1_box=False, score_target="object"):
    modes = [(m, m.training) for m in model.modules()]
    model.eval()
    rng = np.random.default_rng(0)
    total, n = 0.0, 0
    for s in scenes:
        for start in range(0, len(s) - clip, max(1, (len(s) - clip) // 3)):
            loss, _ = clip_loss(model, s, start, clip, rng, stage, stage1_box, score_target=score_target)
            total, n = total + float(loss), n + 1
    for m, training in modes:
        m.train(training)
    return total / max(1, n)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="folder of SEED.npz from make_dataset.py")
    ap.add_argument("--train-seeds", required=True)
    ap.add_argument("--val-seeds", default="")
    ap.add_argument("--out", required=True, help="run folder (log, checkpoint, weights)")
    ap.add_argument("--preset", default="small", choices=sorted(PRESETS))
    ap.add_argument("--pooling", default="geometric", choices=["geometric", "average"],
                    help="average: the ablation without geometric-aware pooling")
    ap.add_argument("--steps1", type=int, default=2000, help="single-view steps (one frame each)")
    ap.add_argument("--steps2", type=int, default=500, help="sequence steps (one clip each)")
    ap.add_argument("--clip", type=int, default=8, help="adjacent frames per stage-2 clip")
    ap.add_argument("--stage1-box", action="store_true",
                    help="also train the box head in stage 1 (the paper adds it in stage 2 only; its 3-D IoU gates "
                         "every learned merge, and stage 2's few clips leave it untrained)")
    ap.add_argument("--augment", action="store_true",
                    help="random quarter turn about z, mirror, scale 0.9-1.1 and sub-voxel shift per sample "
                         "(esam_train/augment.py); validation is never augmented")
    ap.add_argument("--frame-weighting", default="uniform", choices=data.FRAME_WEIGHTINGS,
                    help="stage 1's frame choice: uniform, or 'instances' (a frame's chance proportional to its GT "
                         "instance count, so multi-object views are drawn more often); stage 2 is always uniform")
    ap.add_argument("--stage2-train", default="all", choices=STAGE2_TRAIN,
                    help="what stage 2 trains: all parameters (the paper), or only the merge head (through the "
                         "contrastive term), so that stage 1's masks, boxes and scores are kept as they are")
    ap.add_argument("--score-target", default="object", choices=SCORE_TARGETS,
                    help="the classification target of a query with an instance: 1 (object: ESAM's), or how completely "
                         "the frame shows that instance (coverage: its 5 cm cells seen here over those seen in its best "
                         "frame of the scene), so that partial views score low, fall under the per-frame score "
                         "threshold or rank below well-seen objects in ESAM's running-mean score; iou-coverage: "
                         "coverage times the IoU of the query's own binarised mask with its instance")
    ap.add_argument("--lr", type=float, default=2e-4)
    ap.add_argument("--lr2", type=float, default=1e-4)
    ap.add_argument("--warmup2", type=int, default=WARMUP_STEPS,
                    help=f"stage-2 warm-up steps (stage 1 always warms up for {WARMUP_STEPS}); a stage 2 of few clips "
                         "needs a shorter one, or its learning rate never decays")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--log-every", type=int, default=25)
    ap.add_argument("--val-every", type=int, default=500)
    ap.add_argument("--checkpoint-every", type=int, default=100)
    ap.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.pt")
    ap.add_argument("--init", default="", help="start from this weights file (same preset and pooling) instead of "
                    "random weights: fine-tuning with a fresh optimizer and schedule")
    a = ap.parse_args()
    if a.warmup2 < 0:
        ap.error(f"--warmup2 {a.warmup2}: must be 0 or more")
    torch.set_num_threads(a.threads)
    fast_sparse.install()
    os.makedirs(a.out, exist_ok=True)
    ckpt_path, log_path = os.path.join(a.out, "checkpoint.pt"), os.path.join(a.out, "log.jsonl")

    cfg = make_config(a.preset, a.pooling)
    train_seeds = parse_seeds(a.train_seeds)
    val_seeds = parse_seeds(a.val_seeds) if a.val_seeds else []
    if set(train_seeds) & set(val_seeds):
        raise SystemExit(f"training and validation seeds overlap: {sorted(set(train_seeds) & set(val_seeds))}")
    train = data.load_scenes(a.data, train_seeds)
    val = data.load_scenes(a.data, val_seeds)
    sampler = data.FrameSampler(train, a.frame_weighting)
    print(f"{len(train)} training scenes ({sum(map(len, train))} frames), {len(val)} validation; preset {a.preset}, "
          f"pooling {a.pooling}", flush=True)

    torch.manual_seed(a.seed)
    model = ESAM(cfg)
    init_weights(model, a.seed)
    if a.init:
        start = weights_io.load(a.init)
        theirs, ours = start.state_dict(), model.state_dict()
        if {k: tuple(v.shape) for k, v in theirs.items()} != {k: tuple(v.shape) for k, v in ours.items()}:
            raise SystemExit(f"--init {a.init}: its parameters differ from preset {a.preset} / pooling {a.pooling}")
        model.load_state_dict(theirs)
        same = start.cfg.to_json() == cfg.to_json()
        print(f"initialised from {a.init}" + ("" if same else f" (same parameters; the configuration is preset "
              f"{a.preset}'s, e.g. its mask_pred_mode {cfg.mask_pred_mode})"), flush=True)
    model.train()
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=0.05)
    state = {"stage": 1, "step": 0, "seconds": 0.0}
    rng = np.random.default_rng(a.seed)
    if a.resume and os.path.exists(ckpt_path):
        ck = torch.load(ckpt_path)
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["optimizer"])
        state = ck["state"]
        rng.bit_generator.state = ck["rng"]
        torch.set_rng_state(ck["torch_rng"])
        print(f"resumed at stage {state['stage']} step {state['step']}", flush=True)
    elif a.resume:
        print(f"--resume: no {ckpt_path}, starting fresh", flush=True)

    def save_checkpoint():
        tmp = ckpt_path + ".tmp"
        torch.save({"model": model.state_dict(), "optimizer": opt.state_dict(), "state": state,
                    "rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(), "config": cfg.to_json(),
                    "args": vars(a)}, tmp)
        os.replace(tmp, ckpt_path)

    log = open(log_path, "a")
    while state["stage"] <= 2:
        stage = state["stage"]
        steps, base_lr, warmup = (a.steps1, a.lr, WARMUP_STEPS) if stage == 1 else (a.steps2, a.lr2, a.warmup2)
        clip = 1 if stage == 1 else a.clip
        set_trainable(model, stage, a.stage2_train)
        window = []
        while state["step"] < steps:
            start_time = time.time()
            step = state["step"]
            for g in opt.param_groups:
                g["lr"] = lr_at(step, steps, base_lr, warmup)
            scene, start = sampler.draw(rng, clip)
            transform = augment.random_transform(rng, cfg.voxel_size) if a.augment else None
            loss, parts = clip_loss(model, scene, start, clip, rng, stage, a.stage1_box, transform, a.score_target)
            opt.zero_grad(set_to_none=True)
            if loss.requires_grad:   # not so for a merge-head-only clip without an instance in two frames
                loss.backward()
                torch.nn.utils.clip_grad_norm_(model.parameters(), 5.0)
                opt.step()
            state["step"] += 1
            state["seconds"] += time.time() - start_time
            window.append(float(loss))
            if state["step"] % a.log_every == 0 or state["step"] == steps:
                row = {"stage": stage, "step": state["step"], "loss": round(float(loss), 5),
                       "loss_mean": round(sum(window) / len(window), 5),   # over the steps since the last row
                       **{k: round(v, 5) for k, v in parts.items()}, "lr": opt.param_groups[0]["lr"],
                       "seconds": round(state["seconds"], 1)}
                if val and (state["step"] % a.val_every == 0 or state["step"] == steps):
                    row["val_loss"] = round(validate(model, val, stage, clip, a.stage1_box, a.score_target), 5)
                window.clear()
                log.write(json.dumps(row) + "\n")
                log.flush()
                print(json.dumps(row), flush=True)
            if state["step"] % a.checkpoint_every == 0:
                save_checkpoint()
        state["stage"], state["step"] = stage + 1, 0
        save_checkpoint()

    model.eval()
    out_path = os.path.join(a.out, "weights.safetensors")
    weights_io.save(out_path + ".tmp", cfg, model.state_dict())
    os.replace(out_path + ".tmp", out_path)
    summary = {"preset": a.preset, "pooling": a.pooling, "train_seeds": a.train_seeds, "val_seeds": a.val_seeds,
               "init": a.init, "stage1_box": a.stage1_box, "augment": a.augment, "steps1": a.steps1,
               "steps2": a.steps2, "warmup2": a.warmup2, "clip": a.clip, "seed": a.seed, "threads": a.threads,
               "frame_weighting": a.frame_weighting, "stage2_train": a.stage2_train, "score_target": a.score_target,
               "training_seconds": round(state["seconds"], 1), "config": json.loads(cfg.to_json())}
    json.dump(summary, open(os.path.join(a.out, "training.json"), "w"), indent=1)
    print(f"wrote {out_path} ({state['seconds'] / 60:.1f} min of training)", flush=True)


if __name__ == "__main__":
    main()
