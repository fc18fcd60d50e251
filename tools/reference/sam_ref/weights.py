"""SAM weights files: the expected tensor layout per architecture, saving (atomic) and loading."""
import hashlib
import json
import os
from collections import OrderedDict
from typing import Dict, Tuple

import numpy as np

from esam_ref import safetensors_io

from .config import SamConfig

FORMAT, FORMAT_VERSION = "esam-vk-sam", "1"


def layout(cfg: SamConfig) -> "OrderedDict[str, Tuple[int, ...]]":
    """Every tensor name -> shape a weights file of this architecture holds (PyTorch layouts)."""
    out = OrderedDict()

    def conv_bn(name, cout, cin, k):
        out[name + ".c.weight"] = (cout, cin, k, k)
        out[name + ".c.bias"] = (cout,)

    def linear(name, cout, cin):
        out[name + ".weight"] = (cout, cin)
        out[name + ".bias"] = (cout,)

    def norm(name, c):
        out[name + ".weight"] = (c,)
        out[name + ".bias"] = (c,)

    E = cfg.embed_dims
    p = "image_encoder."
    conv_bn(p + "patch_embed.seq.0", E[0] // 2, cfg.in_chans, 3)
    conv_bn(p + "patch_embed.seq.2", E[0], E[0] // 2, 3)
    hidden = int(E[0] * cfg.mbconv_expand_ratio)
    for L in range(4):
        for i in range(cfg.depths[L]):
            b = f"{p}layers.{L}.blocks.{i}."
            if L == 0:
                conv_bn(b + "conv1", hidden, E[0], 1)
                conv_bn(b + "conv2", hidden, 1, 3)
                conv_bn(b + "conv3", E[0], hidden, 1)
                continue
            n, h, mlp = cfg.window_sizes[L] ** 2, cfg.num_heads[L], int(E[L] * cfg.mlp_ratio)
            norm(b + "attn.norm", E[L])
            linear(b + "attn.qkv", 3 * E[L], E[L])
            out[b + "attn.attention_bias_table"] = (h, n, n)
            linear(b + "attn.proj", E[L], E[L])
            conv_bn(b + "local_conv", E[L], 1, 3)
            norm(b + "mlp.norm", E[L])
            linear(b + "mlp.fc1", mlp, E[L])
            linear(b + "mlp.fc2", E[L], mlp)
        if L < 3:
            d = f"{p}layers.{L}.downsample."
            conv_bn(d + "conv1", E[L + 1], E[L], 1)
            conv_bn(d + "conv2", E[L + 1], 1, 3)
            conv_bn(d + "conv3", E[L + 1], E[L + 1], 1)
    out[p + "neck.0.weight"] = (cfg.neck_dim, E[3], 1, 1)
    norm(p + "neck.1", cfg.neck_dim)
    out[p + "neck.2.weight"] = (cfg.neck_dim, cfg.neck_dim, 3, 3)
    norm(p + "neck.3", cfg.neck_dim)

    dc = cfg.decoder
    D, M, ds = dc.transformer_dim, dc.num_mask_tokens, dc.transformer_dim // dc.attention_downsample
    p = "prompt_encoder."
    out[p + "pe_layer.positional_encoding_gaussian_matrix"] = (2, D // 2)
    for i in range(4):
        out[f"{p}point_embeddings.{i}.weight"] = (1, D)
    out[p + "not_a_point_embed.weight"] = (1, D)
    out[p + "no_mask_embed.weight"] = (1, D)

    p = "mask_decoder."
    out[p + "iou_token.weight"] = (1, D)
    out[p + "mask_tokens.weight"] = (M, D)

    def attention(name, internal):
        for k in ("q", "k", "v"):
            linear(f"{name}.{k}_proj", internal, D)
        linear(name + ".out_proj", D, internal)

    t = p + "transformer."
    for i in range(dc.depth):
        l = f"{t}layers.{i}."
        attention(l + "self_attn", D)
        norm(l + "norm1", D)
        attention(l + "cross_attn_token_to_image", ds)
        norm(l + "norm2", D)
        linear(l + "mlp.lin1", dc.mlp_dim, D)
        linear(l + "mlp.lin2", D, dc.mlp_dim)
        norm(l + "norm3", D)
        norm(l + "norm4", D)
        attention(l + "cross_attn_image_to_token", ds)
    attention(t + "final_attn_token_to_image", ds)
    norm(t + "norm_final_attn", D)
    out[p + "output_upscaling.0.weight"] = (D, D // 4, 2, 2)
    out[p + "output_upscaling.0.bias"] = (D // 4,)
    norm(p + "output_upscaling.1", D // 4)
    out[p + "output_upscaling.3.weight"] = (D // 4, D // 8, 2, 2)
    out[p + "output_upscaling.3.bias"] = (D // 8,)
    for m in range(M):
        h = f"{p}output_hypernetworks_mlps.{m}.layers."
        linear(h + "0", D, D)
        linear(h + "1", D, D)
        linear(h + "2", D // 8, D)
    dims = [D] + [dc.iou_head_hidden_dim] * (dc.iou_head_depth - 1) + [M]
    for j in range(dc.iou_head_depth):
        linear(f"{p}iou_prediction_head.layers.{j}", dims[j + 1], dims[j])
    return out


def layout_errors(cfg: SamConfig, shapes: Dict[str, Tuple[int, ...]]) -> list:
    """Missing, unexpected and mis-shaped tensors, one message each (empty when the layout matches)."""
    want = layout(cfg)
    errs = [f"missing {k} {list(s)}" for k, s in want.items() if k not in shapes]
    errs += [f"unexpected {k} {list(shapes[k])}" for k in shapes if k not in want]
    errs += [f"{k} has shape {list(shapes[k])}, expected {list(s)}" for k, s in want.items()
             if k in shapes and tuple(shapes[k]) != tuple(s)]
    return errs


def metadata(cfg: SamConfig, source: dict) -> Dict[str, str]:
    return {"format": FORMAT, "format_version": FORMAT_VERSION, "architecture": cfg.to_json(),
            "source": json.dumps(source, sort_keys=True)}


def save(path: str, cfg: SamConfig, tensors: Dict[str, np.ndarray], source: dict) -> None:
    """Checks the layout, then writes f32 safetensors through a temporary file renamed into place."""
    errs = layout_errors(cfg, {k: tuple(v.shape) for k, v in tensors.items()})
    if errs:
        raise ValueError(f"{path}: refusing to write a bad SAM weights file: " + "; ".join(errs))
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        safetensors_io.write(tmp, {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in tensors.items()},
                             metadata(cfg, source))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def load(path: str) -> Tuple[SamConfig, Dict[str, np.ndarray], dict]:
    """(architecture, tensors, source) of a SAM weights file; every layout error in one exception."""
    tensors, meta = safetensors_io.read(path)
    if meta.get("format") != FORMAT or meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{path}: not an {FORMAT} v{FORMAT_VERSION} file (metadata format="
                         f"{meta.get('format')!r} version={meta.get('format_version')!r})")
    cfg = SamConfig.from_json(meta["architecture"])
    errs = layout_errors(cfg, {k: tuple(v.shape) for k, v in tensors.items()})
    errs += [f"{k} is {v.dtype}, expected float32" for k, v in tensors.items() if v.dtype != np.float32]
    if errs:
        raise ValueError(f"{path}: bad SAM weights file: " + "; ".join(errs))
    return cfg, tensors, json.loads(meta.get("source", "{}"))


def sha256(path: str) -> str:
    """The file's SHA-256 as hex, read in 4 MiB chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 22), b""):
            h.update(chunk)
    return h.hexdigest()
