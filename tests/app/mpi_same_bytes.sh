#!/usr/bin/env bash
# `mpirun -np 2 glint simulate|gap|calibrate` writes the same bytes as one process (both estimators).
# Usage: mpi_same_bytes.sh GLINT MPIEXEC SOURCE_DIR
set -euo pipefail
glint=$1 mpiexec=$2 src=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mpi() { "$mpiexec" --allow-run-as-root --oversubscribe -np 2 "$glint" "$@"; }
grid='positions.grid={ min = [3.0, 3.0, 2.0], max = [8.0, 9.0, 6.0], steps = [6, 7, 2] }'
scene="$src/scenes/mouse4-lambert.toml"
fail=0
same() { if cmp -s "$1" "$2"; then echo "same bytes: $(basename "$1")"; else echo "DIFFERENT: $1 $2"; fail=1; fi; }

"$glint" simulate "$scene" --set "$grid" --set simulation.samples=2000 --out "$tmp/one" --quiet
mpi simulate "$scene" --set "$grid" --set simulation.samples=2000 --out "$tmp/two" --quiet
same "$tmp/one/measurements.csv" "$tmp/two/measurements.csv"

"$glint" simulate "$scene" --set "$grid" --model ideal-sum --out "$tmp/one_ideal" --quiet
mpi simulate "$scene" --set "$grid" --model ideal-sum --out "$tmp/two_ideal" --quiet
same "$tmp/one_ideal/measurements.csv" "$tmp/two_ideal/measurements.csv"

# The bidirectional estimator (the receivers' paths on their own streams) on the hand over a board.
hand="$src/scenes/hand-left.toml"
bidir=(--model raytrace --set simulation.estimator=bidirectional --set simulation.samples=1000
       --set 'positions.grid={ min = [5.0, 5.5, 7.0], max = [6.0, 6.5, 13.0], steps = [2, 2, 3] }')  # 3 blocks of 4
"$glint" simulate "$hand" "${bidir[@]}" --out "$tmp/one_bidir" --quiet
mpi simulate "$hand" "${bidir[@]}" --out "$tmp/two_bidir" --quiet
same "$tmp/one_bidir/measurements.csv" "$tmp/two_bidir/measurements.csv"
grep -v '"date"' "$tmp/one_bidir/meta.json" > "$tmp/one_bidir/meta.nodate"
grep -v '"date"' "$tmp/two_bidir/meta.json" > "$tmp/two_bidir/meta.nodate"
same "$tmp/one_bidir/meta.nodate" "$tmp/two_bidir/meta.nodate"

"$glint" gap "$scene" --set simulation.samples=1000 --out "$tmp/gap1" --quiet
mpi gap "$scene" --set simulation.samples=1000 --out "$tmp/gap2" --quiet
for f in gap.csv gap.npy pairs.csv summary.json summary.md; do same "$tmp/gap1/$f" "$tmp/gap2/$f"; done

"$glint" calibrate "$scene" --set calibration.samples=1000 --out "$tmp/m1.json" --quiet
mpi calibrate "$scene" --set calibration.samples=1000 --out "$tmp/m2.json" --quiet
same "$tmp/m1.json" "$tmp/m2.json"
exit $fail
