#!/usr/bin/env bash
# Where instancing a mesh object pays: per mesh size, the per-position cost of the rebuilt
# scene minus that of the instanced prototype, Delta(S) = rebuilt(S) - instanced(S), from
# `glint bench trace SCENE --threads 1` at two sample counts. Delta = a - b S (a: the BVH
# build in the traced run; b: the instance's traversal overhead per sample per emitter times
# the emitters), so the crossover is S* = a / b samples per emitter: below it instancing is
# faster. Printed beside the cost model's own crossover (glint/raytrace/transport.h,
# InstancingCost) and the fitted beta = a / T, phi = b / E.
# Meshes: icospheres of levels 3..LEVEL (1280 .. 20 * 4^LEVEL triangles, radius 2 cm) as the
# object of scenes/mouse4-lambert.toml (bench/mesh_scene.py) and the hand of scenes/hand-left.toml (2314 triangles).
# Each Delta is the median of REPEATS runs (the two scenes alternate).
# Usage: bench/instancing.sh [BUILD_DIR] [LEVEL] [S1] [S2] [REPEATS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
level="${2:-8}"
s1="${3:-2000}"
s2="${4:-100000}"
repeats="${5:-3}"
glint="$build/app/glint"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for ((L = 3; L <= level; ++L)); do
  "$glint" mesh sphere --level "$L" --radius 2 --out "$work/sphere$L.glb" >/dev/null
done
/usr/bin/python3 - "$glint" "$work" "$level" "$s1" "$s2" "$root" "$repeats" <<'PY'
import os, statistics, subprocess, sys
glint, work, level, s1, s2, root = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]), sys.argv[6]
repeats = int(sys.argv[7])
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(root, "bench"))
from mesh_scene import mesh_scene_args
# The cost model's constants (transport.h, InstancingCost).
BETA, BETA_COMPACT, PHI, COMPACT = 2.0e-6, 0.35e-6, 1.5e-7, 200000
def per_position(scene, samples):
    out = subprocess.run([glint, "bench", "trace"] + scene + ["--samples", str(samples), "--threads", "1"],
                         check=True, capture_output=True, text=True).stdout
    v = dict(line.split(None, 1) for line in out.splitlines() if " " in line)
    return float(v["trace_s_per_position_rebuilt"]), float(v["trace_s_per_position"])
cases = [(mesh_scene_args(root, f"{work}/sphere{L}.glb"), 20 * 4 ** L, 4) for L in range(3, level + 1)]
cases.insert(1, ([f"{root}/scenes/hand-left.toml"], 2314, 4))
print(f"instancing: {'triangles':>9s} {'a (s)':>9s} {'b (s/S)':>9s} {'S* measured':>12s} {'S* model':>10s} "
      f"{'beta (s)':>9s} {'phi (s)':>9s}")
for scene, T, E in cases:
    delta = lambda s: statistics.median(r - i for r, i in (per_position(scene, s) for _ in range(repeats)))
    d1, d2 = delta(s1), delta(s2)
    b = (d1 - d2) / (s2 - s1)
    a = d1 + b * s1
    measured = f"{a / b:12.0f}" if b > 0 and a > 0 else ("      always" if a > 0 else "       never")
    model = (BETA_COMPACT if T >= COMPACT else BETA) * T / (PHI * E)
    print(f"instancing: {T:9d} {a:9.4f} {b:9.2e} {measured} {model:10.0f} {a / T:9.2e} {b / E:9.2e}")
print("instancing: S* = samples per emitter below which the instanced prototype is faster")
PY
