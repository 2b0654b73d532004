#!/usr/bin/env bash
# libFuzzer harnesses with AddressSanitizer and UndefinedBehaviorSanitizer:
#   scripts/fuzz.sh [SECONDS=30]
# builds tests/fuzz with clang into build-fuzz (the libraries too, instrumented), runs each
# harness for SECONDS from the seed corpus in tests/fuzz/corpus (copied: the repository's
# corpus is not changed), prints the executions reached, and fails on any crash, hang,
# leak or sanitizer report.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
seconds=${1:-30}
glint_ensure_packages clang libclang-rt-14-dev
build="$GLINT_ROOT/build-fuzz"
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
CC=clang CXX=clang++ cmake -S "$GLINT_ROOT" -B "$build" -DGLINT_FUZZ=ON -DGLINT_BUILD_TESTS=OFF -DGLINT_BUILD_BENCH=OFF \
  -DGLINT_WITH_MPI=OFF -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS=$flags" >/dev/null
cmake --build "$build" -j "$(nproc 2>/dev/null || echo 2)" >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# A crash, leak or timeout input is kept in build-fuzz/artifacts (not the current folder).
artifacts="$build/artifacts"
mkdir -p "$artifacts"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for h in scene obj measurements localizers journal; do
  mkdir -p "$work/$h"
  cp "$GLINT_ROOT/tests/fuzz/corpus/$h/"* "$work/$h/"
  log="$work/$h.log"
  # -seed fixes libFuzzer's mutation sequence, so a CI run is reproducible (FUZZ_SEED overrides).
  if "$build/tests/fuzz/fuzz_$h" "$work/$h" -seed="${FUZZ_SEED:-1}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$artifacts/$h-" \
      >"$log" 2>&1; then
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
    echo "fuzz_$h: ${seconds} s, ${runs} executions, no crash, hang, leak or sanitizer report"
  else
    echo "fuzz_$h: FAILED (log below; the input is in $artifacts)"
    tail -60 "$log"
    status=1
  fi
done
exit $status
