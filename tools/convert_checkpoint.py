#!/usr/bin/python3
"""Converts an official ESAM / ESAM-E mmengine checkpoint to an esam-vk weights file (safetensors).

  /usr/bin/python3 tools/convert_checkpoint.py IN.pth OUT.safetensors [--variant esam-e|esam] [--check]

The checkpoint's `state_dict` must hold exactly the official keys and shapes (spec §10); every missing,
unexpected or mis-shaped key is reported in one error. The variant comes from the keys unless given
(BatchNorm statistics in the merge head => esam); the instance / semantic class counts from the head shapes.
"""
import argparse
import dataclasses
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference"))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from esam_ref import config, safetensors_io, weights  # noqa: E402


class ConversionError(Exception):
    pass


def load_state_dict(path: str):
    try:
        ckpt = torch.load(path, map_location="cpu")
    except Exception as e:  # a corrupt or foreign file: say which and why
        raise ConversionError(f"{path}: cannot be read as a PyTorch checkpoint: {e}") from None
    if isinstance(ckpt, dict) and "state_dict" in ckpt:
        sd = ckpt["state_dict"]
    else:
        raise ConversionError(f"{path}: not an mmengine checkpoint (no 'state_dict' entry)")
    if not isinstance(sd, dict) or not all(isinstance(v, torch.Tensor) for v in sd.values()):
        raise ConversionError(f"{path}: 'state_dict' is not a mapping of key -> tensor")
    return sd


def derive_config(sd, variant: str = None) -> config.ModelConfig:
    if variant is None:
        variant = "esam" if "merge_head.net.1.running_mean" in sd else "esam-e"
    cfg = config.preset(variant)
    # Class-aware checkpoints differ only in the head widths (ScanNet: 18 + 1 classes, 20 + 1 semantic).
    if "decoder.out_cls.2.weight" in sd:
        cfg = dataclasses.replace(cfg, num_classes=int(sd["decoder.out_cls.2.weight"].shape[0]) - 1)
    if "decoder.out_sem.weight" in sd:
        cfg = dataclasses.replace(cfg, num_sem_classes=int(sd["decoder.out_sem.weight"].shape[0]) - 1)
    return cfg.validate()


def convert(src: str, dst: str, variant: str = None, check: bool = False) -> config.ModelConfig:
    return convert_state_dict(load_state_dict(src), dst, src, variant, check)


def convert_state_dict(sd, dst: str, src: str, variant: str = None, check: bool = False) -> config.ModelConfig:
    """Asserts the layout of `sd` (from `src`) and writes it to `dst`."""
    cfg = derive_config(sd, variant)
    errors = weights.layout_errors(cfg, {k: tuple(v.shape) for k, v in sd.items()})
    if errors:
        raise ConversionError(f"{src}: does not match the {cfg.variant} layout ({len(errors)} problems):\n  "
                              + "\n  ".join(errors))
    weights.save(dst, cfg, sd)
    if check:
        check_output(sd, dst, cfg)
    return cfg


def check_output(sd, dst: str, cfg: config.ModelConfig) -> None:
    tensors, meta = safetensors_io.read(dst)
    if config.ModelConfig.from_json(meta["config"]) != cfg or meta.get("variant") != cfg.variant:
        raise ConversionError(f"{dst}: metadata does not round-trip")
    if set(tensors) != set(sd):
        raise ConversionError(f"{dst}: key set differs from the checkpoint")
    for k, v in sd.items():
        want = v.detach().to(torch.int64 if k.endswith("num_batches_tracked") else torch.float32).numpy()
        if tensors[k].shape != want.shape or not np.array_equal(tensors[k], want):
            raise ConversionError(f"{dst}: tensor {k} differs from the checkpoint")
    weights.load(dst)  # and it builds a model with strict load_state_dict


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", metavar="IN.pth")
    ap.add_argument("dst", metavar="OUT.safetensors")
    ap.add_argument("--variant", choices=["esam-e", "esam"])
    ap.add_argument("--check", action="store_true", help="re-read the output and compare every tensor")
    args = ap.parse_args(argv)
    try:
        cfg = convert(args.src, args.dst, args.variant, args.check)
    except (ConversionError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    n = len(weights.expected_layout(cfg))
    print(f"{args.dst}: {cfg.variant}, {n} tensors, num_classes {cfg.num_classes}"
          + (", checked" if args.check else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
