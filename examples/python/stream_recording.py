#!/usr/bin/python3
"""Streams a posed RGB-D recording through an esam_vk.Session, frame by frame, as numpy arrays.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/stream_recording.py RECORDING \\
        [--weights models/esam-small.safetensors] [--masks segmenter|sam|auto|DIR] [--every N] \\
        [--max-frames N] [--out DIR] [--no-show]

Prints one line per frame, then the instances, writes the run folder (what `esam run --out` writes)
and shows the segmented map with Open3D when it is installed (python3-open3d).
"""
import argparse
import os
import sys

import numpy as np

import esam_vk

MASK_SOURCES = ("segmenter", "sam", "auto")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("recording", help="recording folder (esam, redwood or tum layout)")
    ap.add_argument("--weights", help="ESAM weights (.safetensors); default: the geometric baseline")
    ap.add_argument("--masks", default="segmenter", help="segmenter, sam, auto, or a folder of per-frame masks")
    ap.add_argument("--every", type=int, default=1, help="use every N-th frame")
    ap.add_argument("--max-frames", type=int, default=0, help="use at most N frames (0 = all)")
    ap.add_argument("--out", default="esam_out", help="run folder to write (default: esam_out)")
    ap.add_argument("--no-show", action="store_true", help="do not open the Open3D viewer")
    args = ap.parse_args()

    try:
        mask_folder = None if args.masks in MASK_SOURCES else args.masks
        rec = esam_vk.Recording(args.recording, masks=mask_folder, every=args.every, max_frames=args.max_frames)
        session = esam_vk.Session(weights=args.weights, masks="segmenter" if mask_folder else args.masks)
        for w in rec.warnings:
            print("warning:", w)
        print(f"{rec.path}: {len(rec)} frames ({rec.format}), segmenter: {session.segmenter}, "
              f"masks: {mask_folder or session.mask_source}")

        for frame in rec:  # the frames as numpy arrays (Session.push_recording(rec, i) does the same in C++)
            report = session.push(frame.rgb, frame.depth, frame.K, frame.pose, masks=frame.masks,
                                  depth_scale=frame.depth_scale, name=frame.name)
            print(report)

        inst = session.instances()
        print(f"\n{len(inst['ids'])} instances")
        print(f"{'id':>5} {'score':>6} {'points':>7}  box (x1 y1 z1  x2 y2 z2, m)")
        for i in range(len(inst["ids"])):
            box = " ".join(f"{v:6.2f}" for v in inst["boxes"][i])
            print(f"{inst['ids'][i]:5d} {inst['scores'][i]:6.3f} {len(inst['points'][i]):7d}  {box}")

        session.write(args.out)
        print(f"wrote {args.out}")
        if not args.no_show:
            show(session.scene(), args.out)
    except esam_vk.Error as e:
        sys.exit(f"error: {e}")


def show(scene, out):
    """The map coloured by instance (grey for none) in Open3D, else the path of the rendered image."""
    try:
        import open3d as o3d
    except ImportError:
        print("open3d is not installed; the rendered result is", os.path.join(out, "render.png"))
        return
    ids = scene["instance"]
    colours = np.full((len(ids), 3), 0.6)
    palette = np.random.default_rng(0).uniform(0.2, 1.0, (int(ids.max(initial=-1)) + 1, 3))
    colours[ids >= 0] = palette[ids[ids >= 0]]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scene["xyz"].astype(np.float64)))
    cloud.colors = o3d.utility.Vector3dVector(colours)
    o3d.visualization.draw_geometries([cloud], window_name="esam_vk instances")


if __name__ == "__main__":
    main()
