#!/usr/bin/env bash
# The libFuzzer targets of tests/fuzz/: configures build-fuzz/ with clang (AddressSanitizer,
# UndefinedBehaviorSanitizer, libFuzzer), builds them, and runs each for SECONDS (default 600) on a corpus
# seeded from tests/fuzz/corpus/<target>/ and the test fixtures. Prints each target's executions per second
# and coverage (libFuzzer's final stats) and fails on the first finding (the crashing input is kept in
# build-fuzz/findings/).
#
#   tools/fuzz.sh [SECONDS] [TARGET ...]      targets: safetensors npy recording_lists processed_frame
#                                                      run_directory image_header (default all)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-600}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(safetensors npy recording_lists processed_frame run_directory image_header)
B=build-fuzz
command -v clang++ > /dev/null || { echo "tools/fuzz.sh needs clang with libFuzzer: apt-get install clang" >&2; exit 1; }
cmake -S . -B "$B" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DESAM_FUZZ=ON \
  -DESAM_BUILD_TESTS=OFF -DESAM_BUILD_PYTHON=OFF > "$B.configure.log" 2>&1 || { cat "$B.configure.log"; exit 1; }
cmake --build "$B" -j "$(nproc)" --target $(printf 'fuzz_%s ' "${TARGETS[@]}")
mkdir -p "$B/findings"
for t in "${TARGETS[@]}"; do
  corpus="$B/corpus/$t"
  mkdir -p "$corpus"
  cp -n tests/fuzz/corpus/"$t"/* "$corpus"/ 2>/dev/null || true
  # The fixtures' small files of the target's kind seed it too.
  case "$t" in
    npy) find tests/fixtures -name '*.npy' -size -8k -exec cp -n {} "$corpus"/ \; ;;
    image_header) find tests/fixtures docs/images -name '*.png' -size -64k -exec cp -n {} "$corpus"/ \; 2>/dev/null || true ;;
  esac
  echo "fuzz_$t: ${SECONDS_EACH} s on $(ls "$corpus" | wc -l) seed(s)"
  ASAN_OPTIONS=detect_leaks=1 "$B/fuzz/fuzz_$t" "$corpus" -max_total_time="$SECONDS_EACH" -max_len=65536 \
    -rss_limit_mb=4096 -timeout=20 -print_final_stats=1 -artifact_prefix="$B/findings/$t-" > "$B/fuzz_$t.log" 2>&1 || {
    tail -n 60 "$B/fuzz_$t.log"; echo "fuzz_$t: FINDING (input in $B/findings/)"; exit 1; }
  grep -E "stat::number_of_executed_units|stat::average_exec_per_sec|cov:" "$B/fuzz_$t.log" | tail -n 3 |
    sed "s/^/  /"
done
