#!/usr/bin/python3
"""The closing table of `make demo`: the learned run beside the geometric baseline (esam eval --json files)."""
import json
import sys


def main():
    if len(sys.argv) != 3:
        raise SystemExit("usage: demo_table.py LEARNED_EVAL.json GEOMETRIC_EVAL.json")
    rows = []
    for name, path in (("ESAM-VK small model, learned merging", sys.argv[1]), ("geometric baseline", sys.argv[2])):
        try:
            e = json.load(open(path))
        except (OSError, ValueError) as err:
            raise SystemExit(f"{path}: {err}")
        rows.append((name, e["ap"], e["ap50"], e["ap25"], e["predictions_kept"], e["gt_instances"]))
    print("\nheld-out scene (seed 900), sam-like masks, class-agnostic instance AP:")
    print(f"  {'':40s} {'AP':>6s} {'AP50':>6s} {'AP25':>6s} {'pred':>5s} {'GT':>4s}")
    for name, ap, ap50, ap25, pred, gt in rows:
        print(f"  {name:40s} {100 * ap:6.1f} {100 * ap50:6.1f} {100 * ap25:6.1f} {pred:5d} {gt:4d}")


if __name__ == "__main__":
    main()
