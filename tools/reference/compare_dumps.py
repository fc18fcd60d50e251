#!/usr/bin/python3
"""Compares two dump directories (DIR/frame_NNNN/*.npy) array by array.

  /usr/bin/python3 tools/reference/compare_dumps.py A B [--tol 1e-5]

Prints the normalised error ||a - b|| / ||b|| per array (B is the reference). Voxel arrays are matched by
coordinate, since voxel order may differ between implementations: level{i}_raw / level{i}_adapted by
level{i}_coords, out_p1 by voxel_coords. Integer arrays must be equal. Exit status 1 if any array fails.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

from esam_ref import dumps  # noqa: E402

COORD_OF = {"out_p1": "voxel_coords", **{f"level{i}_{s}": f"level{i}_coords" for i in range(4) for s in ("raw", "adapted")}}
RUN_ONLY = {"colors", "pixels", "gt_instance", "gt_semantic", "inst_labels"}  # written by `esam run --dump` only
SETS = {"voxel_coords", *[f"level{i}_coords" for i in range(4)]}


def normalised_error(a: np.ndarray, b: np.ndarray) -> float:
    a, b = a.astype(np.float64), b.astype(np.float64)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-30))


def row_order(coords_a: np.ndarray, coords_b: np.ndarray):
    """Index into A for every row of B (by coordinate), or None when the sets differ."""
    ka = {tuple(c): i for i, c in enumerate(coords_a.tolist())}
    idx = [ka.get(tuple(c), -1) for c in coords_b.tolist()]
    return None if len(ka) != len(idx) or -1 in idx else np.array(idx)


def compare_frame(a: dict, b: dict, tol: float, score_tol: float = None):
    rows = []
    for name in sorted(set(a) | set(b)):
        if name not in a or name not in b:
            if name.startswith("input_") or name in RUN_ONLY:
                continue  # a fixture's inputs or `esam run --dump` extras, not a stage
            rows.append((name, "missing in " + ("A" if name not in a else "B"), False))
            continue
        x, y = a[name], b[name]
        if name in SETS:
            same = x.shape == y.shape and row_order(x, y) is not None
            ordered = same and bool((x == y).all())
            text = ("same set and order" if ordered else "same set, other order") if same else "DIFFERENT set"
            rows.append((name, f"{text} of {len(y)}", same))
            continue
        if name in COORD_OF and COORD_OF[name] in a and COORD_OF[name] in b:
            order = row_order(a[COORD_OF[name]], b[COORD_OF[name]])
            if order is None:
                rows.append((name, "coordinate sets differ", False))
                continue
            x = x[order]
        if x.shape != y.shape:
            rows.append((name, f"shape {x.shape} vs {y.shape}", False))
        elif np.issubdtype(y.dtype, np.integer):
            diff = int((x != y).sum())
            rows.append((name, f"{diff} of {y.size} differ", diff == 0))
        else:
            e = normalised_error(x, y)
            limit = score_tol if (name == "inst_scores" and score_tol is not None) else tol
            rows.append((name, f"{e:.3e}", e <= limit))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--tol", type=float, default=1e-5)
    ap.add_argument("--score-tol", type=float, default=None,
                    help="tolerance of inst_scores (default --tol): matrix NMS divides by 1 - IoU of overlapping "
                         "candidates, which amplifies fp32 rounding for a candidate almost covered by a better one")
    args = ap.parse_args(argv)
    frames = sorted(f for f in os.listdir(args.b) if f.startswith("frame_"))
    ok = True
    for f in frames:
        pa = os.path.join(args.a, f)
        if not os.path.isdir(pa):
            print(f"{f}: missing in {args.a}")
            ok = False
            continue
        print(f"{f}:")
        for name, text, good in compare_frame(dumps.read_frame(pa), dumps.read_frame(os.path.join(args.b, f)), args.tol,
                                              args.score_tol):
            print(f"  {name:22s} {text}{'' if good else '   <-- FAIL'}")
            ok &= good
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
