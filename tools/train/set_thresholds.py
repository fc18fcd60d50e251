#!/usr/bin/python3
"""Copies a weights file with other per-frame inference thresholds in its config (spec §6: inst_score_thr,
sp_score_thr, topk_insts, npoint_thr), e.g. to tune the score threshold of a model trained with soft score
targets on validation scenes. The tensors are copied unchanged.

    /usr/bin/python3 tools/train/set_thresholds.py IN.safetensors OUT.safetensors --inst-score-thr 0.2
"""
import argparse
import dataclasses
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "reference"))

from esam_ref import weights as weights_io  # noqa: E402


PROBABILITIES = ("inst_score_thr", "sp_score_thr")
MINIMUM = {"topk_insts": 1, "npoint_thr": 0}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("src")
    ap.add_argument("dst")
    ap.add_argument("--inst-score-thr", type=float)
    ap.add_argument("--sp-score-thr", type=float)
    ap.add_argument("--topk-insts", type=int)
    ap.add_argument("--npoint-thr", type=int)
    a = ap.parse_args()
    if os.path.abspath(a.src) == os.path.abspath(a.dst):
        ap.error("the output must be a new file (the input is kept)")
    changes = {k: v for k, v in (("inst_score_thr", a.inst_score_thr), ("sp_score_thr", a.sp_score_thr),
                                  ("topk_insts", a.topk_insts), ("npoint_thr", a.npoint_thr)) if v is not None}
    if not changes:
        ap.error("nothing to change: give at least one threshold")
    for k, v in changes.items():
        flag = "--" + k.replace("_", "-")
        if k in PROBABILITIES and not (0.0 <= v < 1.0):   # NaN fails too
            ap.error(f"{flag} must be in [0, 1), got {v}")
        if k in MINIMUM and v < MINIMUM[k]:
            ap.error(f"{flag} must be >= {MINIMUM[k]}, got {v}")
    if not os.path.isfile(a.src):
        ap.error(f"{a.src}: no such file")
    try:
        model = weights_io.load(a.src)
    except ValueError as e:
        raise SystemExit(f"set_thresholds.py: {e}")
    cfg = dataclasses.replace(model.cfg, **changes).validate()
    weights_io.save(a.dst + ".tmp", cfg, model.state_dict())   # never a half-written file under the real name
    os.replace(a.dst + ".tmp", a.dst)
    print(f"wrote {a.dst}: " + ", ".join(f"{k} {getattr(model.cfg, k)} -> {v}" for k, v in changes.items()))


if __name__ == "__main__":
    main()
