#!/usr/bin/env bash
# Sweep benchmarks: (1) the 1 -> 2 MPI rank speed-up of a ray-traced hand sweep (one
# thread per rank, so the ranks are the only parallelism), (2) peak RSS of ideal-model
# sweeps of 10^4 and 10^6 positions (constant memory: the rows stream to disk), (3) peak RSS
# of a 1000-sensor sweep.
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

# (3) Many sensors: 16 positions of a 1000-sensor array (10^6 rows a position). The ideal
# blocks hold about 65536 rows, not 4096 positions: memory does not grow with N^2 per block.
python3 - "$tmp/s1000.toml" <<'PY'
import math, sys
lines = ['units = "cm"', '[object]', 'shape = "sphere"', 'radius = 0.5', 'position = [0.0, 0.0, 30.0]', '[positions]',
         'grid = { min = [0.0, 0.0, 20.0], max = [3.0, 3.0, 20.0], steps = [4, 4, 1] }']
for i in range(1000):
    r, a = 1.0 + 0.01 * i, 0.1 * i
    lines += ['[[sensors]]', f'name = "S{i}"', f'position = [{r * math.cos(a):.9f}, {r * math.sin(a):.9f}, 0.0]']
open(sys.argv[1], 'w').write('\n'.join(lines) + '\n')
PY
many=$(/usr/bin/time -f %M "$glint" simulate "$tmp/s1000.toml" --quiet --out "$tmp/s1000" 2>&1 >/dev/null | tail -1)
echo "1000 sensors x 16 positions ($(du -m "$tmp/s1000/measurements.csv" | cut -f1) MB of rows): peak RSS ${many} kB"
