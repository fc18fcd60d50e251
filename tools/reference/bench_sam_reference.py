#!/usr/bin/env python3
"""Times the PyTorch SAM reference (sam_ref) on the CPU: the baseline of `esam bench sam`.

Usage: bench_sam_reference.py --weights W.safetensors --input input.npy --prompts prompts.npy
                              [--batch 16] [--reps 2] [--threads 2] --json OUT
input.npy: float32 [3, S, S] preprocessed; prompts.npy: float32 [P, 2] clicks in the model frame.
Reports the best encoder time and the decoder time per prompt (decoding `batch` prompts at once).
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from sam_ref.model import Sam, single_clicks  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--weights", required=True)
    ap.add_argument("--input", required=True)
    ap.add_argument("--prompts", required=True)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", required=True)
    a = ap.parse_args(argv)
    torch.set_num_threads(a.threads)
    model = Sam.from_file(a.weights)
    image = np.load(a.input)
    prompts = np.load(a.prompts)[: a.batch]
    coords, labels = single_clicks(prompts)
    enc_ms, dec_ms, emb = [], [], None
    with torch.no_grad():
        for _ in range(max(1, a.reps)):
            t = time.perf_counter()
            emb = model.encode(image)["image_embedding"]
            enc_ms.append((time.perf_counter() - t) * 1e3)
        for _ in range(max(1, a.reps)):
            t = time.perf_counter()
            model.decode(emb, coords, labels)
            dec_ms.append((time.perf_counter() - t) * 1e3)
    out = {"encoder_ms_best": min(enc_ms), "decoder_ms_per_prompt_best": min(dec_ms) / len(prompts),
           "prompts": int(len(prompts)), "threads": a.threads, "torch": torch.__version__}
    with open(a.json, "w") as f:
        json.dump(out, f)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
