#!/usr/bin/python3
"""Times one frame through the PyTorch reference on the CPU, per stage (the baseline for `esam bench model`).

  /usr/bin/python3 tools/reference/bench_reference.py --weights W.safetensors --frame F.npy --superpoints S.npy \
      [--json OUT] [--reps 3] [--threads N]

Stages: backbone (voxelisation, encoder, decoder half, slicing), adapters, pooling, decoder (projections, three
layers, heads), post-processing, merge head. The frame is run once to warm up, then --reps times with the
adapter memory of the previous run (a later-frame pass); the best time per stage is reported, as wall time and as this process's CPU time (on a shared machine the
CPU time is the steadier figure; with --threads 1 it is the single-core time). Also prints the
BLAS library torch uses (OpenBLAS when libopenblas0-pthread is installed, else the system libblas.so.3).
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from esam_ref import blas  # noqa: E402

if "--blas" not in sys.argv or sys.argv[sys.argv.index("--blas") + 1] != "system":
    blas.use("openblas")  # re-executes with OpenBLAS when installed

import numpy as np  # noqa: E402
import torch  # noqa: E402

from esam_ref import weights  # noqa: E402

STAGES = ["backbone", "adapters", "pooling", "decoder", "postprocess", "merge_head"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", required=True)
    ap.add_argument("--frame", required=True)
    ap.add_argument("--superpoints", required=True)
    ap.add_argument("--json")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--threads", type=int, default=torch.get_num_threads())
    ap.add_argument("--blas", choices=["openblas", "system"], default="openblas",
                    help="openblas (when installed: libopenblas0-pthread) or the system's libblas.so.3")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    try:
        model = weights.load(args.weights)
        pts, sp = np.load(args.frame), np.load(args.superpoints)
        model.reset()
        out = model(pts, sp, where=args.frame)           # warm-up (and memory for the timed runs)
        best, totals, cpu = {}, [], []
        for _ in range(args.reps):
            model.timings = {}
            start, start_cpu = time.perf_counter(), time.process_time()
            out = model(pts, sp, where=args.frame)
            totals.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)
            for k, (wall, cpu_s) in model.timings.items():
                if wall < best.get(k, (np.inf, np.inf))[0]:
                    best[k] = (wall, cpu_s)
            model.timings = None
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    s = out["stats"]
    result = {"implementation": "pytorch-reference", "device": "cpu", "torch": torch.__version__,
              "threads": torch.get_num_threads(), "blas": blas.in_use(), "variant": model.cfg.variant,
              "points": s["num_points"], "voxels": s["num_voxels"], "superpoints": s["num_superpoints"],
              "instances": len(out["inst_scores"]), "reps": args.reps,
              "stage_ms": {k: round(1e3 * best.get(k, (0.0, 0.0))[0], 3) for k in STAGES},
              "stage_cpu_ms": {k: round(1e3 * best.get(k, (0.0, 0.0))[1], 3) for k in STAGES},
              "total_ms_best": round(1e3 * min(totals), 3),
              "process_cpu_ms_best": round(1e3 * min(cpu), 3)}  # all threads; shows how loaded the machine was
    print(f"PyTorch reference on the CPU ({result['threads']} threads, torch {torch.__version__})")
    print(f"BLAS: {result['blas']}")
    print(f"{model.cfg.variant}: {s['num_points']} points, {s['num_voxels']} voxels, {s['num_superpoints']} "
          f"superpoints, {result['instances']} instances")
    print(f"  {'stage':12s} {'wall ms':>10s} {'CPU ms':>10s}")
    for k in STAGES:
        print(f"  {k:12s} {result['stage_ms'][k]:10.1f} {result['stage_cpu_ms'][k]:10.1f}")
    print(f"  {'total':12s} {result['total_ms_best']:10.1f} ms wall (best of {args.reps}), "
          f"{result['process_cpu_ms_best']:.1f} ms process CPU time")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
