#!/usr/bin/env bash
# Set up (packages, assets) as demo.sh does, build with tests, run the whole suite with
# ctest in parallel. CI (CI=true) builds with -Werror. Extra arguments go to ctest.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"

jobs=$(nproc 2>/dev/null || echo 2)
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
build="$GLINT_ROOT/build"
cmake -S "$GLINT_ROOT" -B "$build" -DCMAKE_BUILD_TYPE=Release -DGLINT_BUILD_TESTS=ON -DGLINT_WERROR="$werror" >/dev/null
cmake --build "$build" -j "$jobs"
cd "$build"
ctest --output-on-failure -j "$jobs" "$@"
