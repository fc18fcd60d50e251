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
        bias = np.full(cfg.num_classes + 1, 2.0)
        bias[-1] = -1.0
        _fill(cls.bias, bias + rng.normal(bias.shape, 0.1))
        if cfg.box_head:  # boxes of plausible sizes: exp(r) around 0.3-1 m
            reg = dec.out_reg[2]
            _fill(reg.weight, rng.normal(tuple(reg.weight.shape), 0.3 / math.sqrt(d)))
            _fill(reg.bias, np.array([0, 0, 0, -0.7, -0.7, -0.7]) + rng.normal((6,), 0.05))


def calibrate(model: ESAM, frame, rng: Rng) -> Dict[str, object]:
    """One forward pass in calibration mode (first-frame adapters); the merge head's BatchNorms (ESAM) are
    calibrated on all queries. Returns that pass's dumps."""
    Calibration.rng = rng
    try:
        model.reset()
        dumps = model(frame[0], frame[1])
        if model.cfg.merge_head and model.cfg.merge_norm == "batch":
            model.merge_head(torch.from_numpy(dumps["queries"]))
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


def calibrate_decoder(model: ESAM, dumps, frame, rng: Rng) -> None:
    dec, d = model.decoder, model.cfg.d_model
    sp_feats = torch.from_numpy(dumps["sp_feats"])
    p_feat = torch.cat([torch.from_numpy(frame[0][:, :3]), torch.from_numpy(dumps["point_feats"])], dim=1)
    with torch.no_grad():
        for seq in (dec.input_proj, dec.query_proj, dec.x_mask):
            _standardise_input(seq[0], sp_feats, rng)
        _standardise_input(dec.x_pts_mask[0], p_feat, rng)
        sigma = 6.0 / math.sqrt(d)
        _shape_mask_head(dec.x_mask[2], torch.relu(dec.x_mask[0](sp_feats)), rng, sigma, 8.0)
        _shape_mask_head(dec.x_pts_mask[2], torch.relu(dec.x_pts_mask[0](p_feat)), rng, sigma, 8.0)


def shift_point_masks(model: ESAM, frame, target: float, rounds: int = 2) -> None:
    """Moves the point-mask features along the mean query direction so that the median query's final mask
    covers about `target` of the frame (instance-sized masks rather than half the scene)."""
    head = model.decoder.x_pts_mask[2]
    for _ in range(rounds):
        model.reset()
        dumps = model(frame[0], frame[1])
        qn = torch.from_numpy(dumps["queries"])
        logits = torch.from_numpy(dumps[f"mask_logits_{model.cfg.num_decoder_layers}"])
        mean_q = qn.mean(0)
        a = qn @ mean_q / mean_q.dot(mean_q)
        lo, hi = -100.0, 100.0
        for _ in range(60):
            c = 0.5 * (lo + hi)
            frac = ((logits - c * a[:, None]) > 0).to(torch.float32).mean(1).median()
            lo, hi = (c, hi) if frac > target else (lo, c)
        with torch.no_grad():
            head.bias.sub_(c * mean_q / mean_q.dot(mean_q))
    model.reset()


def random_model(cfg: ModelConfig, seed: int) -> ESAM:
    rng = Rng(seed)
    model = ESAM(cfg)
    init_parameters(model, rng)
    n = 3000 if cfg.d_model < 128 else 20000
    frame = synthetic.make_frames(seed ^ 0x5EED, 1, n, window=3.2)[0]
    dumps = calibrate(model, frame, rng)
    calibrate_decoder(model, dumps, frame, rng)
    shift_point_masks(model, frame, 0.15)
    if cfg.merge_head and cfg.merge_norm == "batch":
        calibrate(model, frame, rng)  # again, for the merge head's BatchNorms on the final queries
    return model
