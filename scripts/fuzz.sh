#!/usr/bin/env bash
# Builds chaindyn's libFuzzer targets with clang + ASan + UBSan in build-fuzz/ and runs each for
# the given time on its seed corpus (fuzz/corpus/<target>/). Fails on any crash, sanitizer
# report, leak, timeout (> 10 s per input) or out-of-memory (> FUZZ_RSS_MB). docs/fuzzing.md.
#
#   scripts/fuzz.sh [seconds-per-target]     default 60; 0 = only replay the corpora once
#
# Environment:
#   FUZZ_TARGETS="fuzz_urdf fuzz_mesh_stl"   which targets (default: every one that was built)
#   FUZZ_JOBS=2                              targets fuzzed at the same time (default: nproc)
#   FUZZ_BUILD_DIR=build-fuzz                build folder
#   FUZZ_RSS_MB=1536                         memory limit per fuzzer process
#   FUZZ_ARGS="-use_value_profile=1"         extra libFuzzer flags
#
# New inputs that increase coverage go to $FUZZ_BUILD_DIR/corpus/<target>/ (not into git);
# crash reproducers to $FUZZ_BUILD_DIR/artifacts/<target>/; logs to $FUZZ_BUILD_DIR/logs/.
# Reproduce one: $FUZZ_BUILD_DIR/fuzz/<target> <file>
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=${1:-60}
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "usage: $0 [seconds-per-target]" >&2; exit 2; }
build=${FUZZ_BUILD_DIR:-build-fuzz}
jobs=${FUZZ_JOBS:-$(nproc)}
rss=${FUZZ_RSS_MB:-1536}

command -v clang++ > /dev/null || { echo "fuzz: clang++ not found (scripts/install-deps.sh installs clang)" >&2; exit 1; }

# ---- build: clang, ASan + UBSan, libFuzzer coverage; only the fuzz targets and what they link
# Build type "Fuzz": -O1 keeps the sanitizers' reports readable and compiles fast; no NDEBUG, so
# assert() and Eigen's bounds checks stay on.
t0=$(date +%s)
mkdir -p "$build"
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Fuzz \
  -DCMAKE_CXX_FLAGS_FUZZ="-O1 -gline-tables-only" \
  -DCHAINDYN_FUZZ=ON -DCHAINDYN_SANITIZE=ON -DCHAINDYN_BUILD_TESTS=OFF -DCHAINDYN_BUILD_BENCH=OFF \
  -DCHAINDYN_WITH_DART=OFF > "$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
cmake --build "$build" -j"$(nproc)" --target fuzz_all
echo "fuzz: build took $(( $(date +%s) - t0 )) s"

all=()
for t in fuzz_urdf fuzz_mesh_stl fuzz_mesh_obj fuzz_mesh_dae fuzz_api_request; do
  [[ -x "$build/fuzz/$t" ]] && all+=("$t")
done
read -r -a targets <<< "${FUZZ_TARGETS:-${all[*]}}"
[[ ${#targets[@]} -gt 0 ]] || { echo "fuzz: no fuzz targets were built" >&2; exit 1; }

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/fuzz/lsan.supp:print_suppressions=0}
export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-$(command -v llvm-symbolizer || true)}
mkdir -p "$build/logs"

run_one() {  # target -> exit code of libFuzzer; log in $build/logs/<target>.log
  local t=$1 seeds=fuzz/corpus/$1 work=$build/corpus/$1 art=$build/artifacts/$1
  mkdir -p "$work" "$art"
  local args=(-timeout=10 -rss_limit_mb="$rss" -max_len=16384 -print_final_stats=1
              -artifact_prefix="$art/" -close_fd_mask=1)
  [[ -f "fuzz/$t.dict" ]] && args+=(-dict="fuzz/$t.dict")
  if [[ "$seconds" -eq 0 ]]; then args+=(-runs=0); else args+=(-max_total_time="$seconds"); fi
  # shellcheck disable=SC2086
  "$build/fuzz/$t" "${args[@]}" ${FUZZ_ARGS:-} "$work" "$seeds" > "$build/logs/$t.log" 2>&1
}

# ---- run: up to $jobs targets at a time -------------------------------------------------------
echo "fuzz: ${#targets[@]} targets x ${seconds} s, $jobs at a time: ${targets[*]}"
declare -A pid_of
for t in "${targets[@]}"; do
  while [[ $(jobs -rp | wc -l) -ge $jobs ]]; do wait -n || true; done
  run_one "$t" & pid_of[$t]=$!
done
failed=()
for t in "${targets[@]}"; do
  if wait "${pid_of[$t]}"; then rc=0; else rc=$?; fi
  log=$build/logs/$t.log
  # The last status line ("#N DONE cov: C ft: F corp: ...") and the final stats.
  last=$(grep -E '^#[0-9]+' "$log" | tail -n 1 || true)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
  printf 'fuzz: %-18s rc=%-3s execs=%-9s exec/s=%-6s %s\n' "$t" "$rc" "${execs:-?}" "${rate:-?}" "$last"
  if [[ $rc -ne 0 ]]; then
    failed+=("$t")
    echo "---- $t: last 60 lines of $log"
    tail -n 60 "$log"
    ls -1 "$build/artifacts/$t" 2>/dev/null | sed 's/^/  artifact: /'
  fi
done
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzz: FAILED: ${failed[*]} (reproduce: $build/fuzz/<target> $build/artifacts/<target>/<file>)"
  exit 1
fi
echo "fuzz: all ${#targets[@]} targets passed"
