#!/usr/bin/env bash
# Set up (packages, assets) as demo.sh does, build with tests, run the whole suite with
# ctest in parallel. CI (CI=true) builds with -Werror. Extra arguments go to ctest.
#   scripts/test.sh --sanitize   builds into build-sanitize with ASan + UBSan (leak detection on)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"

jobs=$(nproc 2>/dev/null || echo 2)
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
build="$GLINT_ROOT/build"
extra=()
if [ "${1:-}" = "--sanitize" ]; then
  shift
  build="$GLINT_ROOT/build-sanitize"
  # -O1 with line tables only: a third of RelWithDebInfo's compile time, stack traces keep
  # their lines.
  extra=(-DCMAKE_BUILD_TYPE=None -DGLINT_BUILD_BENCH=OFF
         "-DCMAKE_CXX_FLAGS=-O1 -g1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined")
  export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS="suppressions=$GLINT_ROOT/tests/lsan.supp:print_suppressions=0"
  # llvmpipe rasterises on the calling thread: LeakSanitizer's exit check stops every thread,
  # and its tracer can crash (signal 11) on the OpenGL stack's worker threads as they exit.
  # The pictures are the same bytes with any LP_NUM_THREADS.
  export LP_NUM_THREADS=0
else
  extra=(-DCMAKE_BUILD_TYPE=Release)
fi
cmake -S "$GLINT_ROOT" -B "$build" -DGLINT_BUILD_TESTS=ON -DGLINT_WERROR="$werror" "${extra[@]}" >/dev/null
cmake --build "$build" -j "$jobs"
cd "$build"
ctest --output-on-failure -j "$jobs" "$@"
