#!/usr/bin/python3
"""Random ESAM weights in the official layout, for tests and benchmarks.

  /usr/bin/python3 tools/make_random_weights.py --preset {esam-e,esam,tiny} OUT.safetensors [--seed S]

Kernels and linears are fan-in scaled; every BatchNorm's running statistics come from a calibration pass
over a synthetic frame (perturbed, so means != 0 and variances != 1); decoder input layers are centred on that
frame and the class head leans towards "object", so post-processing keeps several instances (checked here). Runs with the netlib reference BLAS on one thread
by default, so a seed gives the same file on every machine (esam-e takes a few CPU minutes).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference"))

from esam_ref import blas  # noqa: E402

if __name__ == "__main__":
    blas.use("reference")  # netlib BLAS: the same bytes on every CPU (re-executes once)

import torch  # noqa: E402

from esam_ref import config, random_init, synthetic, weights  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", required=True, choices=["esam-e", "esam", "tiny"])
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1, help="torch threads (1 = bit-identical everywhere)")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    cfg = config.preset(args.preset)
    model = random_init.random_model(cfg, args.seed)
    weights.save(args.out, cfg, model.state_dict())
    sd = model.state_dict()
    learnable = sum(p.numel() for p in model.parameters())
    print(f"{args.out}: preset {args.preset}, seed {args.seed}: {len(sd)} tensors, {learnable} learnable parameters "
          f"({learnable / 1e6:.2f} M), {sum(v.numel() for v in sd.values())} stored values")
    # The check: a realistic frame keeps several instances after post-processing.
    n = 3000 if cfg.d_model < 128 else 20000
    frame = synthetic.make_frames(args.seed + 17, 1, n, window=2.4)[0]
    model.reset()
    dumps = model(*frame)
    kept = len(dumps["inst_scores"])
    print(f"check frame: {n} points, {dumps['stats']['num_superpoints']} superpoints -> {kept} instances kept "
          f"(scores {[round(float(s), 3) for s in dumps['inst_scores']]})")
    if kept < 2:
        print("error: fewer than 2 instances kept on the check frame; try another --seed", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
