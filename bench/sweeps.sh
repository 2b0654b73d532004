#!/usr/bin/env bash
# Issue 8 benchmarks: (1) the 1 -> 2 MPI rank speed-up of a ray-traced hand sweep (one
# thread per rank, so the ranks are the only parallelism), (2) peak RSS of ideal-model
# sweeps of 10^4 and 10^6 positions (constant memory: the rows stream to disk).
# Usage: bench/sweeps.sh [BUILD_DIR]   (prints `mpi_speedup` and `rss_ratio` lines)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
glint="${1:-$root/build}/app/glint"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
now() { date +%s.%N; }

if command -v mpirun >/dev/null; then
  grid='positions.grid={ min = [4.5, 5.0, 7.0], max = [6.5, 7.0, 15.0], steps = [4, 4, 9] }'
  t0=$(now); "$glint" simulate "$root/scenes/hand-left.toml" --model raytrace --set "$grid" --threads 1 --quiet --out "$tmp/r1" >/dev/null; t1=$(now)
  mpirun --allow-run-as-root --oversubscribe -np 2 "$glint" simulate "$root/scenes/hand-left.toml" --model raytrace --set "$grid" \
    --threads 1 --quiet --out "$tmp/r2" >/dev/null; t2=$(now)
  cmp -s "$tmp/r1/measurements.csv" "$tmp/r2/measurements.csv" && same=yes || same=NO
  awk -v a="$t0" -v b="$t1" -v c="$t2" -v s="$same" 'BEGIN { printf "mpi: 1 rank %.2f s, 2 ranks %.2f s, same bytes %s\nmpi_speedup %.3f\n", b - a, c - b, s, (b - a) / (c - b) }'
else
  echo "mpi: mpirun not found, skipped"
fi

cat > "$tmp/three.toml" <<'TOML'
units = "cm"
[[sensors]]
name = "A"
position = [0.0, 0.0, 0.0]
[[sensors]]
name = "B"
position = [10.0, 0.0, 0.0]
[[sensors]]
name = "C"
position = [4.0, 8.0, 0.0]
[object]
shape = "sphere"
radius = 0.5
[positions]
grid = { min = [1.0, 1.0, 1.0], max = [9.0, 7.0, 9.0], steps = [100, 100, 1] }
TOML
rss() {  # rss STEPS_Z -> peak RSS in kB
  /usr/bin/time -f %M "$glint" simulate "$tmp/three.toml" --set "positions.grid={ min = [1.0, 1.0, 1.0], max = [9.0, 7.0, 9.0], steps = [100, 100, $1] }" \
    --model ideal-sum --quiet --out "$tmp/ideal$1" 2>&1 >/dev/null | tail -1
}
small=$(rss 1); big=$(rss 100)
rows=$(($(wc -l < "$tmp/ideal100/measurements.csv") - 1))
echo "ideal sweep: 10^4 positions peak RSS ${small} kB, 10^6 positions (${rows} rows, $(du -m "$tmp/ideal100/measurements.csv" | cut -f1) MB) peak RSS ${big} kB"
awk -v a="$small" -v b="$big" 'BEGIN { printf "rss_ratio %.3f\n", b / a }'
