"""Random weights in the official layout with non-trivial BatchNorm statistics, scaled so activations neither
explode nor vanish: kernels and linears get fan-in scaling, then one calibration pass over a synthetic frame
sets every BatchNorm's running statistics from the activations it sees (perturbed), and the class head is
biased towards "object" so post-processing keeps several instances."""
import math
from typing import Dict

import numpy as np
import torch
from torch import nn

from .config import ModelConfig
from .layers import Calibration
from .model import ESAM
from .rng import Rng
from . import synthetic


COMMON = 5.0  # norm of the mask features' shared component (sets how often a row is of one sign only)


def _fill(t: torch.Tensor, values: np.ndarray) -> None:
    t.copy_(torch.from_numpy(values.astype(np.float32)).reshape(t.shape))


def init_parameters(model: ESAM, rng: Rng) -> None:
    cfg = model.cfg
    d = cfg.d_model
    with torch.no_grad():
        for name, p in model.named_parameters():
            shape = tuple(p.shape)
            if name.endswith(".kernel"):
                fan_in = shape[0] if len(shape) == 2 else shape[0] * shape[1]
                _fill(p, rng.normal(shape, 1.0 / math.sqrt(fan_in)))
            elif name.endswith("in_proj_weight") or (name.endswith(".weight") and len(shape) == 2):
                _fill(p, rng.normal(shape, 1.0 / math.sqrt(shape[1])))
            elif name.endswith(".bias") or name.endswith("in_proj_bias"):
                _fill(p, rng.normal(shape, 0.1))
            elif name.endswith(".weight"):                       # LayerNorm / BatchNorm scale
                _fill(p, rng.uniform(shape, 0.7, 1.3))
            else:
                raise AssertionError(f"no init rule for {name}")
        dec = model.decoder
        # Class head towards "object" (index < num_classes), the last column is "no object".
        cls = dec.out_cls[2]
        _fill(cls.weight, rng.normal(tuple(cls.weight.shape), 0.5 / math.sqrt(d)))
        bias = np.full(cfg.num_classes + 1, 3.0)
        bias[-1] = -1.0
        _fill(cls.bias, bias + rng.normal(bias.shape, 0.1))
        if cfg.box_head:  # boxes of plausible sizes: exp(r) around 0.3-1 m
            reg = dec.out_reg[2]
            _fill(reg.weight, rng.normal(tuple(reg.weight.shape), 0.3 / math.sqrt(d)))
            _fill(reg.bias, np.array([0, 0, 0, -0.7, -0.7, -0.7]) + rng.normal((6,), 0.05))


def calibrate(model: ESAM, frame, rng: Rng) -> Dict[str, object]:
    """One forward pass in calibration mode (first-frame adapters). Returns that pass's dumps."""
    Calibration.rng = rng
    try:
        model.reset()
        dumps = model(frame[0], frame[1])
    finally:
        Calibration.rng = None
        model.reset()
    return dumps


def _standardise_input(lin: nn.Linear, x: torch.Tensor, rng: Rng) -> None:
    """Data-dependent init: scale columns by 1 / std of their input and centre the pre-activations, so the
    ReLU after this layer sees varied, zero-mean inputs on a realistic frame."""
    std = x.std(0, unbiased=False).clamp_min(1e-3)
    w = lin.weight / std[None]
    lin.weight.copy_(w)
    lin.bias.copy_(-(w @ x.mean(0)) + torch.from_numpy(rng.normal((w.shape[0],), 0.1).astype(np.float32)))


def _shape_mask_head(lin: nn.Linear, hidden: torch.Tensor, rng: Rng, sigma: float, common: float) -> None:
    """Mask features zero-mean per channel with std sigma, plus a shared random vector of norm `common`, so
    logits are moderate, rows differ in their balance, and a few rows are of one sign only."""
    d = lin.weight.shape[0]
    f = hidden @ lin.weight.t()
    scale = sigma / f.std(0, unbiased=False).clamp_min(1e-6)
    lin.weight.mul_(scale[:, None])
    u = torch.from_numpy(rng.normal((d,)).astype(np.float32))
    lin.bias.copy_(-(f.mean(0) * scale) + common * u / u.norm())


def calibrate_decoder(model: ESAM, sequence, rng: Rng) -> None:
    """Centres and scales the decoder's input layers on the frames of a sequence run with memory (later frames
    carry larger features than the first), then shapes the mask heads."""
    dec, d = model.decoder, model.cfg.d_model
    runs = run_sequence(model, sequence)
    sp_feats = torch.cat([torch.from_numpy(r["sp_feats"]) for r in runs])
    p_feat = torch.cat([torch.cat([torch.from_numpy(f[0][:, :3]), torch.from_numpy(r["point_feats"])], dim=1)
                        for f, r in zip(sequence, runs)])
    with torch.no_grad():
        for seq in (dec.input_proj, dec.query_proj, dec.x_mask):
            _standardise_input(seq[0], sp_feats, rng)
        _standardise_input(dec.x_pts_mask[0], p_feat, rng)
        sigma = 6.0 / math.sqrt(d)
        _shape_mask_head(dec.x_mask[2], torch.relu(dec.x_mask[0](sp_feats)), rng, sigma, COMMON)
        _shape_mask_head(dec.x_pts_mask[2], torch.relu(dec.x_pts_mask[0](p_feat)), rng, sigma, COMMON)


def run_sequence(model: ESAM, sequence):
    model.reset()
    runs = [model(*f) for f in sequence]
    model.reset()
    return runs


def shift_point_masks(model: ESAM, sequence, target: float, rounds: int = 2) -> None:
    """Moves the point-mask features along the mean query direction so that the median query's final mask
    covers about `target` of its frame (instance-sized masks rather than half the scene)."""
    head = model.decoder.x_pts_mask[2]
    level = model.cfg.num_decoder_layers
    for _ in range(rounds):
        runs = run_sequence(model, sequence)
        qn = torch.cat([torch.from_numpy(r["queries"]) for r in runs])
        mean_q = qn.mean(0)
        rows = []  # per query: its logits and its shift per unit of c
        for r in runs:
            q = torch.from_numpy(r["queries"])
            a = q @ mean_q / mean_q.dot(mean_q)
            rows += [(L, float(ai)) for L, ai in zip(torch.from_numpy(r[f"mask_logits_{level}"]), a)]
        lo, hi = -100.0, 100.0
        for _ in range(50):
            c = 0.5 * (lo + hi)
            frac = torch.tensor([float(((L - c * ai) > 0).to(torch.float32).mean()) for L, ai in rows]).median()
            lo, hi = (c, hi) if frac > target else (lo, c)
        with torch.no_grad():
            head.bias.sub_(c * mean_q / mean_q.dot(mean_q))
    model.reset()


def random_model(cfg: ModelConfig, seed: int, sequence=None) -> ESAM:
    """Random weights calibrated on `sequence` (a list of (points, superpoints) frames of one scene), by
    default one synthetic view of a room."""
    rng = Rng(seed)
    model = ESAM(cfg)
    init_parameters(model, rng)
    if sequence is None:
        n = 3000 if cfg.d_model < 128 else 20000
        sequence = synthetic.make_frames(seed ^ 0x5EED, 1, n, window=3.2)
    calibrate(model, sequence[0], rng)
    calibrate_decoder(model, sequence, rng)
    shift_point_masks(model, sequence, 0.15)
    if cfg.merge_head and cfg.merge_norm == "batch":  # the merge head's BatchNorms, on all final queries
        queries = torch.cat([torch.from_numpy(r["queries"]) for r in run_sequence(model, sequence)])
        Calibration.rng = rng
        try:
            with torch.no_grad():
                model.merge_head(queries)
        finally:
            Calibration.rng = None
    return model
