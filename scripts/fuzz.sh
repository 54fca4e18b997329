#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/, -DDD_BUILD_FUZZ=ON with Debian's clang) and runs each for MINUTES
# minutes (default 10), seeded from the repository's own files (tests/fuzz/seeds.txt); prints each fuzzer's
# executions, coverage and findings.
#   bash scripts/fuzz.sh [MINUTES] [TARGET ...]     # e.g. bash scripts/fuzz.sh 1 case_toml run_file
# Needs: apt-get install -y clang libclang-rt-14-dev libomp-dev (plus the build's own packages, scripts/setup.sh).
# Environment: BUILD_DIR (default build-fuzz), JOBS (default 2), FUZZ_FORK (libFuzzer -fork=N; unset = off).
# A crash leaves crash-* / leak-* / timeout-* files in BUILD_DIR/fuzz-findings/<target>/; the exit status is 1.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-10}
shift || true
targets=("$@")
all_targets=(case_toml measurements_toml design_toml calibration_toml results_csv liggghts_dump run_file checkpoint)
[ ${#targets[@]} -gt 0 ] || targets=("${all_targets[@]}")
build=$(realpath -m "${BUILD_DIR:-build-fuzz}")
jobs=${JOBS:-2}

if ! command -v clang++ > /dev/null; then
  echo "fuzz.sh: clang++ not found (apt-get install -y clang libclang-rt-14-dev libomp-dev)" >&2
  exit 2
fi
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DDD_BUILD_FUZZ=ON -DDD_BUILD_TESTS=OFF \
  -DDD_BUILD_BENCH=OFF > "$build.configure.log"
cmake --build "$build" -j "$jobs" --target dem-angles $(printf 'fuzz_%s ' "${targets[@]}")

# Seeds: tests/fuzz/seeds.txt's files, tests/fuzz/corpus/<target>/, and a heap run file and dump.
seeds="$build/fuzz-seeds"
rm -rf "$seeds"
while read -r t globs; do
  mkdir -p "$seeds/$t"
  # shellcheck disable=SC2086  # the globs expand here
  for f in $globs tests/fuzz/corpus/"$t"/*; do if [ -f "$f" ]; then cp "$f" "$seeds/$t/"; fi; done
done < <(grep '^[a-z]' tests/fuzz/seeds.txt)
ASAN_OPTIONS=detect_leaks=0 "$build/dem-angles" synth-heap --radius-mm 12 --out "$seeds/run_file/heap.h5" \
  --dump "$seeds/liggghts_dump/heap.dump" > /dev/null

status=0
summary="$build/fuzz-summary.txt"
: > "$summary"
for t in "${targets[@]}"; do
  corpus="$build/fuzz-corpus/$t"
  findings="$build/fuzz-findings/$t"
  mkdir -p "$corpus" "$findings"
  max_len=65536
  [ "$t" = run_file ] && max_len=262144
  echo "== fuzz_$t: $minutes min"
  log="$build/fuzz-$t.log"
  set +e
  (cd "$findings" && ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=0 "$build/fuzz_$t" \
    -max_total_time=$((minutes * 60)) -max_len=$max_len -timeout=30 -rss_limit_mb=3072 -print_final_stats=1 \
    ${FUZZ_FORK:+-fork=$FUZZ_FORK} "$corpus" "$seeds/$t") > "$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  found=$(ls "$findings" | grep -c -E '^(crash|leak|timeout|oom)-' || true)
  line="fuzz_$t: ${minutes} min, ${execs:-?} executions, coverage ${cov:-?} edges (${ft:-?} features),"
  line+=" corpus $(ls "$corpus" | wc -l) files, findings $found, rc $rc"
  echo "$line" | tee -a "$summary"
  if [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
    status=1
    grep -m 5 -E 'ERROR|SUMMARY|deadly signal|Test unit written' "$log" || true
  fi
done
echo "summary: $summary"
exit $status
