#!/usr/bin/env bash
# The main job: set up (packages, assets), build Release into build/, check the default
# scene and run the ideal-model simulation, then print a short summary.
# Works unchanged on a fresh Debian 12 machine; a second run is fast (nothing reinstalled,
# incremental build).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"

jobs=$(nproc 2>/dev/null || echo 2)
cmake -S "$GLINT_ROOT" -B "$GLINT_ROOT/build" -DCMAKE_BUILD_TYPE=Release -DGLINT_BUILD_TESTS=ON >/dev/null
cmake --build "$GLINT_ROOT/build" -j "$jobs"

glint="$GLINT_ROOT/build/app/glint"
scene="$GLINT_ROOT/scenes/mouse4.toml"
out="$GLINT_ROOT/out/demo"
echo
echo "== glint check $scene"
"$glint" check "$scene"
echo
echo "== glint simulate $scene --model ideal-sum --out $out"
"$glint" simulate "$scene" --model ideal-sum --out "$out"
echo
echo "== summary: P^(-1/2) (the range sum in metres, gain 1) for each sensor pair, cf. 000 Table II"
awk -F, 'NR > 1 && $5 < $6 { printf "  %s%s  %#.5g m\n", $5, $6, 1 / sqrt($7) }' "$out/measurements.csv"

echo
echo "== the localisers on the ideal measurements (every method should land on F5)"
"$glint" localize "$scene" --measurements "$out/measurements.csv" --out "$out/estimates.csv"
awk -F, 'NR > 1 { printf "  %-14s %-12s error %s m\n", $2, $3, $12 }' "$out/estimates.csv"

echo
echo "== the gap study: glint calibrate + glint gap $scene (120 held-out positions)"
"$glint" calibrate "$scene" --out "$out/gap/model.json" --quiet
"$glint" gap "$scene" --calibrated "$out/gap/model.json" --out "$out/gap" --quiet
echo
cat "$out/gap/summary.md"

echo
echo "== the report: glint report $scene --out $out/report (reuses the gap study when present)"
mkdir -p "$out/report"
rm -rf "$out/report/gap" && cp -r "$out/gap" "$out/report/gap"
"$glint" report "$scene" --out "$out/report"
echo "open $out/report/report.html in any browser (every image is beside it)"

echo
echo "== import glint: the hand swept in height, ML and Selig on the ideal model (docs/python.md)"
PYTHONPATH="$GLINT_ROOT/build/python" /usr/bin/python3 "$GLINT_ROOT/python/examples/hand_height.py" \
  --scene "$GLINT_ROOT/scenes/hand-left.toml" --samples 5000 --heights 6 --out "$out/hand-height.png"
