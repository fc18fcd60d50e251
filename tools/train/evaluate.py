#!/usr/bin/python3
"""Scores trained models against the training-free baseline on held-out `esam synth` scenes, through the C++
tools only (`esam synth`, `esam run`, `esam eval`): the numbers of models/README.md.

    /usr/bin/python3 tools/train/evaluate.py --esam build/esam --seeds 900-909 --frames 60 --work build/eval \
        --row "ESAM-VK small=--weights models/esam-small.safetensors" --row "geometric baseline=--merge geometric" \
        [--masks sam-like] [--markdown table.md] [--jobs 2]

Each --row is "NAME=esam run flags". Prints and writes a table of AP / AP50 / AP25 (the mean over the scenes of
each scene's class-agnostic AP from `esam eval`) and the run's wall time per frame.
"""
import argparse
import concurrent.futures
import json
import os
import shlex
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from esam_train.commands import run  # noqa: E402
from esam_train.seeds import parse_seeds  # noqa: E402


def scene_for(esam, work, seed, frames):
    d = os.path.join(work, f"scene_{seed}_{frames}")
    if not os.path.exists(os.path.join(d, "gt", "scene.json")):
        run([esam, "synth", "--out", d, "--seed", str(seed), "--frames", str(frames), "--force"])
    return d


def score(esam, work, name, flags, scene, seed, masks, reuse):
    out = os.path.join(work, "runs", "".join(c if c.isalnum() else "_" for c in name), str(seed))
    cmd = [esam, "run", scene, "--masks", os.path.join(scene, "masks", masks), "--out", out] + shlex.split(flags)
    stamp, result = os.path.join(out, "evaluate.json"), None
    if reuse and os.path.exists(stamp):
        saved = json.load(open(stamp))
        if saved.get("command") == cmd:
            return saved["result"]
    start = time.time()
    run(cmd)
    wall = time.time() - start
    js = os.path.join(out, "eval.json")
    run([esam, "eval", "--pred", out, "--gt", scene, "--json", js])
    e = json.load(open(js))
    frames = json.load(open(os.path.join(out, "summary.json")))["frames"]["processed"]
    result = {"ap": e["ap"], "ap50": e["ap50"], "ap25": e["ap25"], "wall_s": wall, "frames": frames}
    json.dump({"command": cmd, "result": result}, open(stamp, "w"))
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--esam", default="build/esam")
    ap.add_argument("--seeds", required=True)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--masks", default="sam-like")
    ap.add_argument("--work", required=True)
    ap.add_argument("--row", action="append", required=True, help='"NAME=esam run flags"')
    ap.add_argument("--markdown", help="also write the table here")
    ap.add_argument("--json", help="also write every per-scene number here")
    ap.add_argument("--jobs", type=int, default=1, help="runs in parallel")
    ap.add_argument("--reuse", action="store_true", help="keep a run done before with the same command")
    a = ap.parse_args()
    rows = []
    for r in a.row:
        name, sep, flags = r.partition("=")
        if not sep:
            raise SystemExit(f"--row {r!r}: expected NAME=FLAGS")
        rows.append((name.strip(), flags.strip()))
    seeds = parse_seeds(a.seeds)
    scenes = {s: scene_for(a.esam, a.work, s, a.frames) for s in seeds}
    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = {pool.submit(score, a.esam, a.work, n, f, scenes[s], s, a.masks, a.reuse): (n, s) for n, f in rows for s in seeds}
        for fut in concurrent.futures.as_completed(futures):
            n, s = futures[fut]
            results.setdefault(n, {})[s] = fut.result()
            print(f"{n} / seed {s}: {json.dumps(results[n][s])}", flush=True)
    lines = [f"| {a.masks} masks, seeds {a.seeds}, {a.frames} frames | AP | AP50 | AP25 | s / frame |",
             "|---|---|---|---|---|"]
    for n, _ in rows:
        per = [results[n][s] for s in seeds]
        mean = lambda k: 100 * sum(p[k] for p in per) / len(per)
        spf = sum(p["wall_s"] for p in per) / max(1, sum(p["frames"] or 0 for p in per))
        lines.append(f"| {n} | {mean('ap'):.1f} | {mean('ap50'):.1f} | {mean('ap25'):.1f} | {spf:.2f} |")
    table = "\n".join(lines)
    print(table)
    if a.markdown:
        open(a.markdown, "w").write(table + "\n")
    if a.json:
        json.dump(results, open(a.json, "w"), indent=1)


if __name__ == "__main__":
    sys.exit(main())
