#!/usr/bin/env python3
"""Measures SAM's masks against the other 2D mask sources on held-out synthetic scenes.

For each seed: `esam synth` (if the scene is missing), `esam sam` once per frame with several
selections from one decode (--variants), then for every mask source (the SAM variants, the synthetic
scene's sam-like / oracle presets, the built-in segmenter):
  - the 2D measure: `esam eval --masks SRC --gt SCENE` (masks per frame, objects found, classes);
  - 3D: `esam run --masks SRC` with the geometric baseline and with the shipped model, scored by
    `esam eval` (AP / AP50 / AP25).
Writes OUT/results.json and OUT/results.md (means over the seeds).

Usage: measure_sam_quality.py --esam build/esam --out DIR [--seeds 900-909] [--frames 40] [--every 4]
       [--prompts segments|grid] [--variants whole,sam,whole+cut,sam+cut] [--model models/esam-small.safetensors]
"""
import argparse
import json
import os
import subprocess
import sys
import time


def sh(cmd, log):
    t = time.time()
    with open(log, "a") as f:
        f.write("$ " + " ".join(cmd) + "\n")
        f.flush()
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        raise SystemExit(f"failed ({r.returncode}): {' '.join(cmd)} (see {log})")
    return time.time() - t


def seeds(text):
    out = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--esam", default="build/esam")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", default="900-909")
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--every", type=int, default=4)
    ap.add_argument("--prompts", default="segments")
    ap.add_argument("--points-per-side", type=int, default=16)
    ap.add_argument("--variants", default="whole,sam,whole+cut,sam+cut")
    ap.add_argument("--model", default="models/esam-small.safetensors")
    ap.add_argument("--no-3d", action="store_true", help="only the 2D measure")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    log = os.path.join(a.out, "log.txt")
    results = {"settings": vars(a), "scenes": {}}
    prior = os.path.join(a.out, "results.json")
    if os.path.exists(prior):  # a continued measurement keeps the scenes already done with these settings
        with open(prior) as f:
            old = json.load(f)
        if {k: v for k, v in old["settings"].items() if k != "seeds"} == {k: v for k, v in vars(a).items() if k != "seeds"}:
            results["scenes"] = old["scenes"]
    variants = a.variants.split(",")
    for seed in seeds(a.seeds):
        if str(seed) in results["scenes"]:
            continue
        scene = os.path.join(a.out, f"scene_{seed}")
        if not os.path.exists(os.path.join(scene, "gt", "scene.json")):  # esam synth writes it last
            sh([a.esam, "synth", "--out", scene, "--seed", str(seed), "--frames", str(a.frames), "--force"], log)
        samdir = os.path.join(a.out, f"sam_{seed}")
        t_sam = sh([a.esam, "sam", scene, "--out", samdir, "--every", str(a.every), "--sam-prompts", a.prompts,
                    "--points-per-side", str(a.points_per_side), "--variants", a.variants], log)
        sources = {f"sam:{v}": os.path.join(samdir, v) for v in variants}
        sources.update({"sam-like": os.path.join(scene, "masks", "sam-like"),
                        "oracle": os.path.join(scene, "masks", "oracle"), "segmenter": "segmenter"})
        res = {"sam_seconds": t_sam}
        for name, src in sources.items():
            r = {}
            q = os.path.join(a.out, f"q_{seed}_{name.replace(':', '_')}.json")
            sh([a.esam, "eval", "--masks", src, "--gt", scene, "--every", str(a.every), "--json", q], log)
            with open(q) as f:
                j = json.load(f)
            r["2d"] = {"masks_per_frame": j["masks_per_frame"], "found": j["found_fraction"],
                       **{c: j["classes"][c]["fraction"] for c in ("whole", "part", "stuff", "mixed")}}
            if not a.no_3d:
                for mode in ("geometric", "learned"):
                    run = os.path.join(a.out, f"run_{seed}_{name.replace(':', '_')}_{mode}")
                    cmd = [a.esam, "run", scene, "--out", run, "--every", str(a.every), "--masks", src]
                    cmd += ["--merge", "geometric"] if mode == "geometric" else ["--weights", a.model]
                    sh(cmd, log)
                    ev = run + "_eval.json"
                    sh([a.esam, "eval", "--pred", run, "--gt", scene, "--json", ev], log)
                    with open(ev) as f:
                        e = json.load(f)
                    r[mode] = {k: e[k] for k in ("ap", "ap50", "ap25")}
            res[name] = r
            print(f"seed {seed} {name}: {json.dumps(r)}", flush=True)
        results["scenes"][str(seed)] = res
        with open(os.path.join(a.out, "results.json"), "w") as f:
            json.dump(results, f, indent=1)
    write_table(results, os.path.join(a.out, "results.md"))
    return 0


def write_table(results, path):
    scenes = results["scenes"]
    names = [k for k in next(iter(scenes.values())) if k != "sam_seconds"]
    def mean(get):
        vals = [get(s) for s in scenes.values()]
        vals = [v for v in vals if v is not None]
        return sum(vals) / len(vals) if vals else float("nan")
    lines = [f"Means over seeds {', '.join(scenes)} (every {results['settings']['every']}th of "
             f"{results['settings']['frames']} frames, {results['settings']['prompts']} prompts).", "",
             "| masks | per frame | found | whole | part | stuff | mixed | geometric AP / AP50 / AP25 | shipped model AP / AP50 / AP25 |",
             "|---|---|---|---|---|---|---|---|---|"]
    for n in names:
        row = [n, f"{mean(lambda s: s[n]['2d']['masks_per_frame']):.1f}",
               f"{100 * mean(lambda s: s[n]['2d']['found']):.0f} %"]
        row += [f"{100 * mean(lambda s, c=c: s[n]['2d'][c]):.0f} %" for c in ("whole", "part", "stuff", "mixed")]
        for mode in ("geometric", "learned"):
            if mode in next(iter(scenes.values()))[n]:
                row.append(" / ".join(f"{100 * mean(lambda s, k=k: s[n][mode][k]):.1f}" for k in ("ap", "ap50", "ap25")))
            else:
                row.append("–")
        lines.append("| " + " | ".join(row) + " |")
    secs = mean(lambda s: s["sam_seconds"])
    lines += ["", f"`esam sam` took {secs:.0f} s per scene on average (all variants from one decode per frame)."]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
