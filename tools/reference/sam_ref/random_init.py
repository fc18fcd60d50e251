"""Random weights of a given SAM architecture, scaled so activations neither vanish nor explode (fan-in
scaled convs / linears, LayerNorm weights near 1, random attention-bias tables). Machine-independent: the
splitmix64 generator of esam_ref."""
from typing import Dict

import numpy as np

from esam_ref.rng import Rng

from . import weights
from .config import SamConfig


def random_weights(cfg: SamConfig, seed: int) -> Dict[str, np.ndarray]:
    rng = Rng(seed)
    out = {}
    for name, shape in weights.layout(cfg).items():
        leaf = name.rsplit(".", 1)[-1]
        if name.endswith("attention_bias_table"):
            a = rng.normal(shape, 0.5)
        elif name.endswith("positional_encoding_gaussian_matrix"):
            a = rng.normal(shape, 1.0)
        elif leaf == "weight" and len(shape) == 1:  # LayerNorm / LayerNorm2d
            a = 1.0 + rng.normal(shape, 0.1)
        elif leaf == "bias":
            a = rng.normal(shape, 0.05)
        elif "output_upscaling" in name:  # ConvTranspose [in, out, k, k]: each output sums `in` taps
            a = rng.normal(shape, 1.0 / np.sqrt(shape[0]))
        elif len(shape) == 4:  # Conv [out, in/groups, k, k]
            a = rng.normal(shape, 1.0 / np.sqrt(np.prod(shape[1:])))
        elif "embed" in name or "token" in name:
            a = rng.normal(shape, 0.5)
        else:  # Linear [out, in]
            a = rng.normal(shape, 1.0 / np.sqrt(shape[1]))
        out[name] = a.astype(np.float32)
    return out
