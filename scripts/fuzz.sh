#!/usr/bin/env bash
# Fuzzes every event-file reader with libFuzzer (clang, ASan + UBSan) for a bounded time:
#   scripts/fuzz.sh [SECONDS_PER_TARGET=60] [TARGETS...=dat evt2 evt3 text]
# Builds in build-fuzz/ (log: build-fuzz/build.log). Seeds: the first 3000 bytes of the
# recordings in ../shared/recorded/events/ and two small text files. Crashes are saved as
# build-fuzz/fuzz/crash-<target>-*; turn each into a regression test in
# tests/core/event_file_errors_test.cc.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("${@:-dat evt2 evt3 text}")
read -r -a targets <<< "${targets[*]}"

mkdir -p build-fuzz
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DEVTRAJ_BUILD_FUZZERS=ON -DEVTRAJ_SANITIZE=ON -DEVTRAJ_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link" > build-fuzz/build.log
cmake --build build-fuzz -j2 --target $(printf 'fuzz_%s ' "${targets[@]}") >> build-fuzz/build.log

work=build-fuzz/fuzz
mkdir -p "$work"
shared=../shared/recorded/events
for t in "${targets[@]}"; do
  corpus="$work/corpus-$t"
  mkdir -p "$corpus"
  # the first input byte is the fuzzer's option byte (bit 0: pass a sensor size)
  case "$t" in
    dat) seeds=("$shared/NCARS_obj_004397_td.dat") ;;
    evt2) seeds=("$shared/sparklers_evt2.raw") ;;
    evt3) seeds=("$shared/pedestrians_evt3.raw" "$shared/evt3_sample.raw") ;;
    text) seeds=() ;;
  esac
  for s in "${seeds[@]}"; do
    [ -f "$s" ] && { printf '\0'; head -c 3000 "$s"; } > "$corpus/seed-$(basename "$s")"
  done
  printf '\0# width=8 height=4\n1 2 3 1\n0.5 1 1 -1\n' > "$corpus/seed-text-1"
  printf '\001346 260\n0.000100000 10 20 1\n0.003811 96 133 0\n' > "$corpus/seed-text-2"
  echo "fuzz_$t: ${seconds}s"
  (cd "$work" && ../tests/fuzz/fuzz_"$t" -max_total_time="$seconds" -max_len=4096 \
    -timeout=10 -rss_limit_mb=1024 -artifact_prefix="crash-$t-" -print_final_stats=1 \
    "corpus-$t" 2>&1 | tail -n 12)
done
