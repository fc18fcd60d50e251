#!/usr/bin/env python3
"""Plot the memory record of an `esam run` (summary.json "memory_per_100_frames") as an SVG line chart.

Usage: tools/plot_memory.py RUN/summary.json OUT.svg [--title TEXT]

Lines: host RSS, device memory held by the Vulkan context, and the map + merger state, in MiB, against the
stream position; the map's occupied voxels on a second axis. Standard library only.
"""
import argparse
import json
import sys

W, H = 760, 360
LEFT, RIGHT, TOP, BOTTOM = 70, 80, 40, 50
COLOURS = {"host RSS": "#1f77b4", "device memory": "#d62728", "map + merger state": "#2ca02c", "map voxels": "#7f7f7f"}


def nice_ceiling(v):
    """The smallest 1, 2 or 5 × 10^k at or above v (v > 0)."""
    p = 1.0
    while p * 10 <= v:
        p *= 10
    while p > v:
        p /= 10
    for m in (1, 2, 5, 10):
        if m * p >= v:
            return m * p
    return 10 * p


def polyline(xs, ys, xmax, ymax, colour, dashed=False):
    pts = []
    for x, y in zip(xs, ys):
        px = LEFT + (W - LEFT - RIGHT) * (x / xmax if xmax else 0)
        py = H - BOTTOM - (H - TOP - BOTTOM) * (y / ymax if ymax else 0)
        pts.append(f"{px:.1f},{py:.1f}")
    dash = ' stroke-dasharray="6,4"' if dashed else ""
    return f'<polyline fill="none" stroke="{colour}" stroke-width="2"{dash} points="{" ".join(pts)}"/>'


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("summary")
    ap.add_argument("out")
    ap.add_argument("--title", default="")
    a = ap.parse_args(argv)
    with open(a.summary) as f:
        doc = json.load(f)
    samples = doc.get("memory_per_100_frames")
    if not samples:
        sys.exit(f"plot_memory.py: {a.summary}: no memory_per_100_frames (a summary.json of esam run is needed)")
    mib = 1 << 20
    xs = [s["frame"] for s in samples]
    series = {"host RSS": [s["host_rss_bytes"] / mib for s in samples],
              "device memory": [s["device_bytes"] / mib for s in samples],
              "map + merger state": [s["state_bytes"] / mib for s in samples]}
    voxels = [s["map_points"] for s in samples]
    xmax = max(xs) or 1
    ymax = nice_ceiling(max(max(v) for v in series.values()) * 1.05 or 1)
    vmax = nice_ceiling(max(voxels) * 1.05 or 1)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>']
    title = a.title or f"memory over {doc.get('frames', {}).get('processed', len(xs))} frames ({doc.get('segmenter', '')})"
    out.append(f'<text x="{W / 2}" y="22" text-anchor="middle" font-size="14">{title}</text>')
    x0, x1, y0, y1 = LEFT, W - RIGHT, H - BOTTOM, TOP
    out.append(f'<line x1="{x0}" y1="{y0}" x2="{x1}" y2="{y0}" stroke="black"/>')
    out.append(f'<line x1="{x0}" y1="{y0}" x2="{x0}" y2="{y1}" stroke="black"/>')
    out.append(f'<line x1="{x1}" y1="{y0}" x2="{x1}" y2="{y1}" stroke="{COLOURS["map voxels"]}"/>')
    for k in range(6):
        fy = y0 - (y0 - y1) * k / 5
        out.append(f'<line x1="{x0}" y1="{fy:.1f}" x2="{x1}" y2="{fy:.1f}" stroke="#e0e0e0"/>')
        out.append(f'<text x="{x0 - 6}" y="{fy + 4:.1f}" text-anchor="end">{ymax * k / 5:g}</text>')
        out.append(f'<text x="{x1 + 6}" y="{fy + 4:.1f}" fill="{COLOURS["map voxels"]}">{vmax * k / 5:,.0f}</text>')
        fx = x0 + (x1 - x0) * k / 5
        out.append(f'<text x="{fx:.1f}" y="{y0 + 18}" text-anchor="middle">{xmax * k / 5:,.0f}</text>')
    out.append(f'<text x="{(x0 + x1) / 2}" y="{H - 10}" text-anchor="middle">frame</text>')
    out.append(f'<text x="16" y="{(y0 + y1) / 2}" text-anchor="middle" transform="rotate(-90 16 {(y0 + y1) / 2})">MiB</text>')
    out.append(f'<text x="{W - 14}" y="{(y0 + y1) / 2}" text-anchor="middle" fill="{COLOURS["map voxels"]}" '
               f'transform="rotate(90 {W - 14} {(y0 + y1) / 2})">map voxels</text>')
    for name, ys in series.items():
        out.append(polyline(xs, ys, xmax, ymax, COLOURS[name]))
    out.append(polyline(xs, voxels, xmax, vmax, COLOURS["map voxels"], dashed=True))
    for i, name in enumerate(list(series) + ["map voxels"]):
        lx, ly = x0 + 12 + 150 * i, y1 + 8
        out.append(f'<line x1="{lx}" y1="{ly}" x2="{lx + 22}" y2="{ly}" stroke="{COLOURS[name]}" stroke-width="2"'
                   + (' stroke-dasharray="6,4"' if name == "map voxels" else "") + "/>")
        out.append(f'<text x="{lx + 28}" y="{ly + 4}">{name}</text>')
    out.append("</svg>")
    with open(a.out, "w") as f:
        f.write("\n".join(out) + "\n")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
