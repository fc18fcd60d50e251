#!/usr/bin/env bash
# The soak: a 2,000-frame synthetic stream of one room (its path walked 10 times back and forth) through
# `esam run` with the shipped model, memory recorded every 100 frames (summary.json memory_per_100_frames)
# and plotted. Memory must stay flat once the room is covered: the script fails if host RSS or device memory
# grows by more than 10 % between frame 500 and the last frame (the map itself still gains voxels from
# depth noise on every revisit, so host memory is not expected to be exactly flat).
#
#   tools/soak.sh [OUT]        (default build/soak; BUILD=dir picks the build folder; FRAMES=N, LAPS=N)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
OUT=${1:-$BUILD/soak}
FRAMES=${FRAMES:-2000}
LAPS=${LAPS:-10}
"$BUILD/esam" synth --out "$OUT/scene" --seed 950 --frames "$FRAMES" --laps "$LAPS" --size 320x240 --force
"$BUILD/esam" run "$OUT/scene" --masks "$OUT/scene/masks/sam-like" --weights models/esam-small.safetensors --out "$OUT/run"
python3 tools/plot_memory.py "$OUT/run/summary.json" "$OUT/memory.svg" \
  --title "esam run: $FRAMES frames of one room ($LAPS laps), shipped model, every 100 frames"
python3 - "$OUT/run/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["memory_per_100_frames"]
base = next((m for m in s if m["frame"] >= 500), s[0])
last = s[-1]
mib = 1 << 20
bad = False
for key in ("host_rss_bytes", "device_bytes", "state_bytes"):
    growth = (last[key] - base[key]) / base[key] if base[key] else 0.0
    print(f"{key}: {base[key] / mib:.1f} MiB at frame {base['frame']}, {last[key] / mib:.1f} MiB at frame {last['frame']} "
          f"({100 * growth:+.1f} %)")
    bad |= key != "state_bytes" and growth > 0.10
print(f"map voxels: {base['map_points']} -> {last['map_points']}, stored instances: {base['stored']} -> {last['stored']}")
sys.exit("soak: memory grew after the room was covered" if bad else 0)
PY
