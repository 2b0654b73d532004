#!/usr/bin/env bash
# The command line's outputs on the shipped scenes are the bytes recorded in
# tests/data/cli-outputs.sha256 (simulate, gap, calibrate, localize, crlb, layout, paper,
# pictures): tests/app/cli_same_outputs.sh GLINT_EXE SOURCE_DIR
set -euo pipefail
glint=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$src/tests/app/cli_outputs.sh" "$glint" "$src" "$work/run" > "$work/manifest" 2> "$work/stderr" || {
  echo "cli_outputs.sh failed:"; cat "$work/stderr"; exit 1; }
if ! diff "$src/tests/data/cli-outputs.sha256" "$work/manifest"; then
  echo "FAILED: the outputs above (< recorded, > now) differ from the recorded bytes"
  exit 1
fi
echo "$(wc -l < "$work/manifest") outputs, every one the recorded bytes"
