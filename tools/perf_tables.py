#!/usr/bin/env python3
"""Markdown tables from `esam bench --json FILE` outputs and `esam run` summary.json files.

    tools/perf_tables.py RUN.json [RUN2.json ...]                        # tables to stdout
    tools/perf_tables.py --update docs/performance.md RUN.json [...]     # rewrite the marked block

One table per benchmark (gemm, copy, dispatch, sort, spconv, model, sam) and one for the online pipeline
(`esam run`'s summary.json). Every table names the device and driver recorded in its JSON and gives each
figure beside the baseline that the same run measured (Eigen SGEMM, memcpy, std::stable_sort, the PyTorch
reference), as a ratio (> 1: ESAM-VK is faster). Several files with the same benchmark on the same device
and driver are pooled into one table: each cell is the median over the files, and the ratio column also
gives the range. Runs made with `--quick` are marked as smoke tests, not measurements.

With --update FILE, the text between the lines `<!-- perf-tables:begin -->` and `<!-- perf-tables:end -->`
of FILE is replaced by the tables; the rest of the file is kept. Standard library only (any python3).
"""
import argparse
import json
import os
import statistics
import sys

BEGIN = "<!-- perf-tables:begin -->"
END = "<!-- perf-tables:end -->"
BENCHES = ["gemm", "copy", "dispatch", "sort", "spconv", "model", "sam", "stream"]


# ---------------------------------------------------------------------------------------------------
# Formatting helpers

def num(v, digits=None):
    """A number for a table cell: 3 significant digits by default, '—' for missing values."""
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    if digits is not None:
        return f"{v:,.{digits}f}"
    a = abs(v)
    if a == 0:
        return "0"
    if a >= 1000:
        return f"{v:,.0f}"
    if a >= 100:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    if a >= 1:
        return f"{v:.2f}"
    return f"{v:.3g}"


def median(values):
    vals = [v for v in values if isinstance(v, (int, float))]
    return statistics.median(vals) if vals else None


def ratio_cell(values):
    """Median ratio, with the range when several runs were pooled."""
    vals = [v for v in values if isinstance(v, (int, float))]
    if not vals:
        return "—"
    m = statistics.median(vals)
    if len(vals) == 1:
        return f"{m:.2f}"
    return f"{m:.2f} ({min(vals):.2f}–{max(vals):.2f})"


def div(a, b):
    if a is None or b is None or b == 0:
        return None
    return a / b


# ---------------------------------------------------------------------------------------------------
# Per-benchmark rows. Each extractor returns (caption_facts, columns, rows): columns are
# (title, kind) with kind "text", "num" or "ratio"; rows are (key, {title: value}).

def rows_gemm(sec, _doc):
    cols = [("C = A·Bᵀ, M×K×N", "text"), ("case", "text"), ("path", "text"), ("ESAM-VK GFLOP/s", "num"),
            ("Eigen GFLOP/s", "num"), ("ratio", "ratio")]
    rows = []
    for r in sec:
        shape = f"{r['M']}×{r['K']}×{r['N']}"
        rows.append((shape, {"C = A·Bᵀ, M×K×N": shape, "case": r.get("case", ""), "path": r.get("path", ""),
                             "ESAM-VK GFLOP/s": r.get("gflops"), "Eigen GFLOP/s": r.get("eigen_gflops"),
                             "ratio": r.get("ratio")}))
    return [], cols, rows


def rows_copy(sec, _doc):
    cols = [("copy", "text"), ("ESAM-VK GB/s", "num"), ("memcpy GB/s", "num"), ("ratio", "ratio")]
    mib = sec.get("bytes", 0) / (1 << 20)
    rows = [("kernel", {"copy": f"{mib:g} MiB, texel-read copy kernel", "ESAM-VK GB/s": sec.get("kernel_gbps"),
                        "memcpy GB/s": sec.get("memcpy_gbps"), "ratio": sec.get("kernel_ratio")}),
            ("buffer", {"copy": f"{mib:g} MiB, vkCmdCopyBuffer (wall, with submit)",
                        "ESAM-VK GB/s": sec.get("copy_buffer_gbps"), "memcpy GB/s": sec.get("memcpy_gbps"),
                        "ratio": sec.get("copy_buffer_ratio")})]
    return [], cols, rows


def rows_dispatch(sec, _doc):
    cols = [("case", "text"), ("µs", "num")]
    n = sec.get("dispatches", "?")
    rows = [("batch", {"case": f"one dispatch in a batch of {n}", "µs": sec.get("us_per_dispatch")}),
            ("single", {"case": "record + submit + wait of a one-dispatch batch", "µs": sec.get("us_single_batch")})]
    return ["a fixed cost of the runtime and driver: there is no CPU baseline to compare it with"], cols, rows


def rows_sort(sec, _doc):
    cols = [("radix sort, u32 keys + payload", "text"), ("ESAM-VK Mkeys/s (wall)", "num"),
            ("ESAM-VK Mkeys/s (GPU time)", "num"), ("std::stable_sort Mkeys/s", "num"), ("ratio (wall)", "ratio")]
    n = sec.get("n", 0)
    label = f"{n / 1e6:g} M keys" if n >= 1e6 else f"{n:,} keys"
    rows = [("sort", {"radix sort, u32 keys + payload": label, "ESAM-VK Mkeys/s (wall)": sec.get("mkeys_per_s"),
                      "ESAM-VK Mkeys/s (GPU time)": sec.get("mkeys_per_s_gpu_time"),
                      "std::stable_sort Mkeys/s": sec.get("stable_sort_mkeys_per_s"), "ratio (wall)": sec.get("ratio")})]
    return [], cols, rows


def rows_spconv(sec, _doc):
    cols = [("layer", "text"), ("stride", "text"), ("K", "text"), ("Cin→Cout", "text"), ("voxels", "int"),
            ("pairs", "int"), ("map ms", "num"), ("conv ms", "num"), ("map / conv", "ratio"), ("GFLOP/s", "num"),
            ("ratio to dense", "ratio"), ("ratio to same-shape", "ratio")]
    rows = []
    for r in sec.get("layers", []):
        rows.append((r["layer"], {
            "layer": r["layer"], "stride": str(r.get("stride", "")),
            "K": f"{r.get('K', '')}" + (f" (dil. {r['dilation']})" if r.get("dilation", 1) != 1 else ""),
            "Cin→Cout": f"{r.get('cin')}→{r.get('cout')}", "voxels": r.get("voxels"), "pairs": r.get("pairs"),
            "map ms": r.get("map_ms"), "conv ms": r.get("conv_ms"), "map / conv": r.get("map_to_conv"),
            "GFLOP/s": r.get("gflops"), "ratio to dense": r.get("ratio_to_dense"),
            "ratio to same-shape": r.get("ratio_to_same_shape")}))
    facts = []
    if "points" in sec:
        facts.append(f"{num(sec['points'], 0)} points")
    if sec.get("dense_gemm_gflops") is not None:
        facts.append("dense reference GEMM 20000×1728×64 (the better of its runs before and after the layers): "
                     f"{sec['dense_gemm_gflops']:.1f} GFLOP/s")
    return facts, cols, rows


def rows_spconv_full(sec, _doc):
    cols = [("kernel", "text"), ("Cin→Cout", "text"), ("rows", "int"), ("conv ms", "num"), ("GFLOP/s", "num"),
            ("ratio to dense", "ratio")]
    rows = []
    for r in sec.get("full_tables", []):
        key = f"{r['kernel']} {r['cin']}→{r['cout']}"
        rows.append((key, {"kernel": r["kernel"], "Cin→Cout": f"{r['cin']}→{r['cout']}", "rows": r.get("rows"),
                           "conv ms": r.get("conv_ms"), "GFLOP/s": r.get("gflops"),
                           "ratio to dense": r.get("ratio_to_dense")}))
    return ["every one of the 27 offsets present in every row (the kernels' own rates)"], cols, rows


def rows_model(sec, _doc):
    ref = sec.get("reference") or {}
    ref_ms = ref.get("stage_ms") or {}
    cols = [("stage", "text"), ("ESAM-VK ms", "num"), ("GFLOP", "num"), ("GFLOP/s", "num"),
            ("PyTorch reference ms", "num"), ("ratio", "ratio")]
    rows = []
    for s in sec.get("stages", []):
        name, ms, gf = s["stage"], s.get("ms"), s.get("gflop")
        r = ref_ms.get(name)
        if name == "postprocess" and ref_ms:  # ESAM-VK's post-processing stage includes the merge head
            r = (ref_ms.get("postprocess") or 0) + (ref_ms.get("merge_head") or 0)
        if name in ("upload", "voxelize"):
            r = None  # the reference counts these inside its backbone
        rows.append((name, {"stage": name, "ESAM-VK ms": ms, "GFLOP": gf if gf else None,
                            "GFLOP/s": div(gf, ms * 1e-3) if gf and ms else None, "PyTorch reference ms": r,
                            "ratio": div(r, ms)}))
    total_ref = ref.get("total_ms_best")
    rows.append(("total", {"stage": "**total**", "ESAM-VK ms": sec.get("total_ms"), "GFLOP": sec.get("total_gflop"),
                           "GFLOP/s": div(sec.get("total_gflop"), (sec.get("total_ms") or 0) * 1e-3),
                           "PyTorch reference ms": total_ref, "ratio": div(total_ref, sec.get("total_ms"))}))
    facts = [f"weights {os.path.basename(str(sec.get('weights', '?')))} (variant {sec.get('variant', '?')})",
             f"{num(sec.get('points'), 0)} points, {sec.get('superpoints', '?')} superpoints (the timed frame)",
             f"{sec.get('instances', '?')} instance" + ("" if sec.get("instances") == 1 else "s") + " kept"]
    if sec.get("peak_device_bytes"):
        facts.append(f"peak device memory {sec['peak_device_bytes'] / (1 << 20):.0f} MiB")
    if ref.get("blas"):
        facts.append(f"reference: PyTorch {ref.get('torch', '?')} on the CPU ({ref.get('threads', '?')} torch threads), "
                     f"BLAS {ref['blas']}")
    elif ref.get("error"):
        facts.append(f"reference unavailable: {ref['error']}")
    else:
        facts.append("no reference in this run (`--quick` or `--no-reference`): no ratio")
    return [f for f in facts if f], cols, rows


def rows_sam(sec, _doc):
    if "skipped" in sec:
        return [f"skipped: {sec['skipped']}"], [("case", "text")], []
    ref = sec.get("reference") or {}
    cols = [("case", "text"), ("ESAM-VK ms", "num"), ("GFLOP/s", "num"), ("PyTorch reference ms", "num"),
            ("ratio", "ratio")]
    enc = sec.get("encoder", {})
    r_enc = ref.get("encoder_ms_best")
    rows = [("encoder", {"case": "encoder, one image", "ESAM-VK ms": enc.get("ms"), "GFLOP/s": enc.get("gflops"),
                         "PyTorch reference ms": r_enc, "ratio": div(r_enc, enc.get("ms"))})]
    for d in sec.get("decoder", []):
        b, ran = d.get("batch"), d.get("batch_run", d.get("batch"))
        label = f"decoder, per prompt, batch {b}" + (f" (ran {ran})" if ran != b else "")
        r = ref.get("decoder_ms_per_prompt_best") if b == ref.get("prompts", 16) else None
        rows.append((f"decoder {b}", {"case": label, "ESAM-VK ms": d.get("ms_per_prompt"), "GFLOP/s": d.get("gflops"),
                                      "PyTorch reference ms": r, "ratio": div(r, d.get("ms_per_prompt"))}))
    for g in sec.get("generator", []):
        label = f"mask generator, one frame, {g.get('prompts_mode')} prompts ({g.get('prompts')}), {g.get('masks')} masks"
        rows.append((f"generator {g.get('prompts_mode')}", {"case": label, "ESAM-VK ms": g.get("ms")}))
    facts = [f"weights {os.path.basename(str(sec.get('weights', '?')))} (image size {sec.get('img_size', '?')})",
             f"frame: {sec.get('frame', '?')}"]
    if sec.get("peak_device_bytes"):
        facts.append(f"peak device memory {sec['peak_device_bytes'] / (1 << 20):.0f} MiB")
    if ref.get("encoder_ms_best") is not None:
        facts.append(f"reference: PyTorch {ref.get('torch', '?')} on the CPU ({ref.get('threads', '?')} threads), "
                     f"decoder at batch {ref.get('prompts', '?')}")
    else:
        facts.append("no reference in this run (`--quick` or `--no-reference`): no ratio; the generator has none")
    return facts, cols, rows


def rows_stream(sec, _doc):
    """One row per order (in order = the baseline, overlapped), then the ratio row."""
    cols = [("order", "text"), ("first ms", "num"), ("p50 ms", "num"), ("p95 ms", "num"), ("p99 ms", "num"),
            ("max ms", "num"), ("p99/p50", "ratio"), ("first/p50", "ratio"), ("frames/s", "num"),
            ("stage sum ms", "num"), ("measured push ms", "num")]
    rows = []
    for key in ("in_order", "overlapped"):
        r = sec.get(key) or {}
        lat = r.get("latency_ms") or {}
        rows.append((key, {"order": r.get("order", key), "first ms": lat.get("first"), "p50 ms": lat.get("p50"),
                           "p95 ms": lat.get("p95"), "p99 ms": lat.get("p99"), "max ms": lat.get("max"),
                           "p99/p50": r.get("p99_over_p50"), "first/p50": r.get("first_over_p50"),
                           "frames/s": r.get("frames_per_s"), "stage sum ms": r.get("stage_sum_mean_ms"),
                           "measured push ms": (r.get("wall_ms") or {}).get("mean")}))
    a, b = sec.get("in_order") or {}, sec.get("overlapped") or {}
    rows.append(("ratio", {"order": "**speed-up of overlapped over in order**",
                           "p50 ms": div((a.get("latency_ms") or {}).get("p50"), (b.get("latency_ms") or {}).get("p50")),
                           "frames/s": sec.get("overlap_speedup_fps")}))
    weights = os.path.basename(str(sec.get("weights") or "")) or "none (geometric baseline)"
    facts = [f"recording {short_path(str(sec.get('recording', '?')))}, {sec.get('frames', '?')} frames of "
             f"{num(sec.get('points'), 0)} points, masks {sec.get('masks', '?')}, weights {weights}",
             f"the last of {len(sec.get('rounds', [])) // 2} rounds of both orders; the network warmed up before each "
             "stream; stage sum = the mean sum of a frame's timed stages, measured push = the mean time around the call"]
    return facts, cols, rows


def variant_of_stream(sec):
    return f"{os.path.basename(str(sec.get('weights')))}|{sec.get('frames')}|{sec.get('points')}|{sec.get('masks')}"


def short_path(text):
    """The last two components of every absolute or relative path in text (table cells stay short)."""
    words = []
    for w in str(text).split(" "):
        if "/" in w:
            parts = [x for x in w.split("/") if x]
            w = "/".join(parts[-2:]) if parts else w
        words.append(w)
    return " ".join(words)


def rows_online(doc):
    cols = [("run", "text"), ("device", "text"), ("segmenter / merge", "text"), ("masks", "text"), ("frames", "int"),
            ("frames/s", "num"), ("first frame ms", "num"), ("mean ms", "num"), ("p50 ms", "num"), ("p95 ms", "num"),
            ("max ms", "num"), ("warm-up ms", "num")]
    lat = doc.get("latency_ms", {})
    frames = doc.get("frames", {})
    name = os.path.basename(os.path.normpath(str(doc.get("input", "?"))))
    seg = short_path(doc.get("segmenter", "?"))
    masks = short_path(doc.get("mask_source", "?"))
    device = str(doc.get("device", "?"))
    row = {"run": name, "device": device, "segmenter / merge": f"{seg} / {doc.get('merge', '?')}", "masks": masks,
           "frames": frames.get("processed") if isinstance(frames, dict) else frames,
           "frames/s": doc.get("frames_per_s"), "first frame ms": lat.get("first"), "mean ms": lat.get("mean"),
           "p50 ms": lat.get("p50"), "p95 ms": lat.get("p95"), "max ms": lat.get("max"),
           "warm-up ms": doc.get("warm_up_ms") or None}
    return cols, (f"{name}|{device}|{seg}|{doc.get('merge')}|{masks}", row)


# ---------------------------------------------------------------------------------------------------
# Pooling runs and rendering

def render_table(title, facts, cols, runs_rows, nruns, quick, device, driver, sources):
    """runs_rows: one list of (key, values) per run. Cells are medians over the runs that have the key."""
    order, by_key = [], {}
    for rows in runs_rows:
        for key, vals in rows:
            if key not in by_key:
                order.append(key)
                by_key[key] = []
            by_key[key].append(vals)
    out = [f"### {title}", ""]
    where = f"**Device:** {device}" + (f"; **driver:** {driver}" if driver else "")
    runs = f"{nruns} run" + ("s" if nruns != 1 else "") + f" ({', '.join(sources)})"
    pooled = any(len(v) > 1 for v in by_key.values())
    out.append(f"{where}. {runs}" + ("; cells are medians over the runs, ratios with their range" if pooled else "") + ".")
    if facts:
        text = "; ".join(facts)
        out.append(text[0].upper() + text[1:] + ".")
    if quick:
        out.append("")
        out.append("> **`--quick` run: small sizes, a smoke test of the benchmark, not a measurement.**")
    out.append("")
    out.append("| " + " | ".join(c for c, _ in cols) + " |")
    out.append("|" + "|".join("---" for _ in cols) + "|")
    for key in order:
        vals = by_key[key]
        cells = []
        for c, kind in cols:
            col = [v.get(c) for v in vals]
            if kind == "text":
                cells.append(next((x for x in col if x not in (None, "")), ""))
            elif kind == "ratio":
                cells.append(ratio_cell(col))
            elif kind == "int":
                m = median(col)
                cells.append("—" if m is None else f"{round(m):,}")
            else:
                cells.append(num(median(col)))
        out.append("| " + " | ".join(cells) + " |")
    out.append("")
    return out


def variant_of(bench, sec):
    """Runs pool only when they measured the same thing: the same weights for model and sam, the same sizes."""
    if not isinstance(sec, dict):
        return ""
    if bench == "model":
        return f"{sec.get('variant')}|{os.path.basename(str(sec.get('weights')))}|{sec.get('points')}"
    if bench == "sam":
        return f"{os.path.basename(str(sec.get('weights')))}|{sec.get('img_size')}|{sec.get('frame')}"
    if bench == "stream":
        return variant_of_stream(sec)
    if bench == "copy":
        return str(sec.get("bytes"))
    if bench == "sort":
        return str(sec.get("n"))
    return ""


def load(path):
    with open(path) as f:
        try:
            return json.load(f)
        except json.JSONDecodeError as e:
            sys.exit(f"perf_tables.py: {path}: not JSON: {e}")


def tables(paths):
    groups = {}  # (bench, device, driver, quick) -> list of (source, section)
    online = []  # (source, doc)
    for p in paths:
        doc = load(p)
        src = os.path.basename(p)
        if doc.get("format") == "esam-vk-run-summary":
            parent = os.path.basename(os.path.dirname(os.path.abspath(p)))
            online.append((f"{parent}/{src}", doc))
            continue
        if "device" not in doc:
            sys.exit(f"perf_tables.py: {p}: neither `esam bench --json` output nor an `esam run` summary.json")
        found = False
        for b in BENCHES:
            if b in doc:
                found = True
                key = (b, doc["device"], doc.get("driver", ""), bool(doc.get("quick")), variant_of(b, doc[b]))
                groups.setdefault(key, []).append((src, doc[b], doc))
        if not found:
            sys.exit(f"perf_tables.py: {p}: no benchmark section ({', '.join(BENCHES)})")

    out = []
    titles = {"gemm": "`esam bench gemm`: dense GEMM against Eigen SGEMM",
              "copy": "`esam bench copy`: buffer copies against memcpy",
              "dispatch": "`esam bench dispatch`: the cost of a dispatch",
              "sort": "`esam bench sort`: radix sort against std::stable_sort",
              "spconv": "`esam bench spconv`: the backbone's sparse-conv layers against the dense GEMM",
              "model": "`esam bench model`: one online frame through the network against the PyTorch reference",
              "sam": "`esam bench sam`: SAM's encoder, decoder and mask generator against the PyTorch reference",
              "stream": "`esam bench stream`: a recording through the whole online session, overlapped against in order"}
    extract = {"gemm": rows_gemm, "copy": rows_copy, "dispatch": rows_dispatch, "sort": rows_sort,
               "spconv": rows_spconv, "model": rows_model, "sam": rows_sam, "stream": rows_stream}
    for b in BENCHES:
        for (bench, device, driver, quick, _), runs in sorted(((k, v) for k, v in groups.items() if k[0] == b),
                                                              key=lambda kv: kv[0][1:]):
            sources = [s for s, _, _ in runs]
            facts, cols, _ = extract[b](runs[0][1], runs[0][2])
            runs_rows = [extract[b](sec, doc)[2] for _, sec, doc in runs]
            out += render_table(titles[b], facts, cols, runs_rows, len(runs), quick, device, driver, sources)
            if b == "spconv" and any(sec.get("full_tables") for _, sec, _ in runs):
                facts2, cols2, _ = rows_spconv_full(runs[0][1], runs[0][2])
                rr = [rows_spconv_full(sec, doc)[2] for _, sec, doc in runs]
                out += render_table("`esam bench spconv`, full tables: pair-list and tile kernels", facts2, cols2, rr,
                                    len(runs), quick, device, driver, sources)
    if online:
        cols, _ = rows_online(online[0][1])
        runs_rows = [[rows_online(d)[1]] for _, d in online]
        facts = ["`esam run` has no baseline measured in the same run, so this table gives absolute times: per frame, "
                 "every stage included; the first frame also pays for pipelines the warm-up did not build; "
                 "frames/s is over the whole run (device set-up and warm-up included)"]
        out += render_table("The online pipeline: `esam run` (summary.json)", facts, cols, runs_rows, len(online), False,
                            "see the device column", "", [s for s, _ in online])
    return "\n".join(out).rstrip() + "\n"


def update(path, text):
    with open(path) as f:
        doc = f.read()
    b, e = doc.find(BEGIN), doc.find(END)
    if b < 0 or e < 0 or e < b:
        sys.exit(f"perf_tables.py: {path}: needs the lines {BEGIN} and {END}, in that order")
    new = doc[: b + len(BEGIN)] + "\n" + text + doc[e:]
    with open(path, "w") as f:
        f.write(new)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", nargs="+", help="esam bench --json outputs and/or esam run summary.json files")
    ap.add_argument("--update", metavar="FILE", help="rewrite the block between the perf-tables markers of FILE")
    a = ap.parse_args(argv)
    for p in a.json:
        if not os.path.isfile(p):
            sys.exit(f"perf_tables.py: {p}: no such file")
    text = tables(a.json)
    if a.update:
        update(a.update, text)
        print(f"updated {a.update}")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
