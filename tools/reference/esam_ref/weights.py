"""Weights files: safetensors with tensors under the official state_dict keys (spec §10) and the metadata
{"format": "esam-vk-weights", "format_version": "1", "variant", "config"}."""
import functools
from typing import Dict, List, Tuple

import numpy as np
import torch

from . import safetensors_io
from .config import ModelConfig
from .model import ESAM

FORMAT, FORMAT_VERSION = "esam-vk-weights", "1"


def expected_layout(cfg: ModelConfig) -> Dict[str, Tuple[Tuple[int, ...], str]]:
    """Key -> (shape, dtype name) of every tensor of a model with this config."""
    return dict(_layout(cfg.to_json()))


@functools.lru_cache(maxsize=8)
def _layout(config_json: str):
    sd = ESAM(ModelConfig.from_json(config_json)).state_dict()  # built once per config: full size is 187 MB
    return tuple((k, (tuple(v.shape), "I64" if k.endswith("num_batches_tracked") else "F32")) for k, v in sd.items())


def layout_errors(cfg: ModelConfig, shapes: Dict[str, Tuple[int, ...]]) -> List[str]:
    """Every missing, unexpected and mis-shaped key, one line each (empty when the set matches)."""
    want = expected_layout(cfg)
    errors = [f"missing key {k} (expected shape {list(want[k][0])})" for k in sorted(set(want) - set(shapes))]
    errors += [f"unexpected key {k} (shape {list(shapes[k])})" for k in sorted(set(shapes) - set(want))]
    errors += [f"key {k} has shape {list(shapes[k])}, expected {list(want[k][0])}"
               for k in sorted(set(want) & set(shapes)) if tuple(shapes[k]) != want[k][0]]
    return errors


def to_numpy_state(state: Dict[str, torch.Tensor]) -> Dict[str, np.ndarray]:
    out = {}
    for k, v in state.items():
        t = v.detach().cpu()
        out[k] = t.to(torch.int64).numpy() if k.endswith("num_batches_tracked") else t.to(torch.float32).numpy()
    return out


def metadata_for(cfg: ModelConfig) -> Dict[str, str]:
    return {"format": FORMAT, "format_version": FORMAT_VERSION, "variant": cfg.variant, "config": cfg.to_json()}


def save(path: str, cfg: ModelConfig, state: Dict[str, torch.Tensor]) -> None:
    errors = layout_errors(cfg, {k: tuple(v.shape) for k, v in state.items()})
    if errors:
        raise ValueError(f"{path}: refusing to write weights that do not match the config:\n  " + "\n  ".join(errors))
    safetensors_io.write(path, to_numpy_state(state), metadata_for(cfg))


def load(path: str, reset_every_frame: bool = False) -> ESAM:
    tensors, meta = safetensors_io.read(path)
    if meta.get("format") != FORMAT or meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{path}: not an {FORMAT} v{FORMAT_VERSION} file (metadata {sorted(meta)})")
    if "config" not in meta:
        raise ValueError(f"{path}: metadata has no 'config'")
    cfg = ModelConfig.from_json(meta["config"])
    errors = layout_errors(cfg, {k: v.shape for k, v in tensors.items()})
    if errors:
        raise ValueError(f"{path}: {len(errors)} key/shape errors:\n  " + "\n  ".join(errors))
    model = ESAM(cfg, reset_every_frame)
    model.load_state_dict({k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in tensors.items()}, strict=True)
    return model
