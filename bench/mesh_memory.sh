#!/usr/bin/env bash
# Memory per triangle of a mesh object: the peak RSS of `glint simulate` (one position, one
# thread; scenes/mouse4-lambert.toml with the mesh as its object, bench/mesh_scene.py) on a
# 1.3 M-triangle icosphere (level 8, radius 2 cm, centre 4 cm above the board), minus the
# peak RSS of the same run on an 80-triangle
# icosphere (level 1: the process, its libraries and the run's fixed cost), divided by the
# difference in triangles. The whole run counts: assimp's import, the conversion, the BVH
# build and the trace. Per mesh format (binary glTF, ASCII PLY, OBJ). Target: <= 150 bytes
# per triangle.
# Usage: bench/mesh_memory.sh [BUILD_DIR] [LEVEL]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
level="${2:-8}"
glint="$build/app/glint"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for f in glb ply obj; do
  "$glint" mesh sphere --level "$level" --radius 2 --out "$work/big.$f" >/dev/null
  "$glint" mesh sphere --level 1 --radius 2 --out "$work/small.$f" >/dev/null
done
/usr/bin/python3 - "$glint" "$work" "$level" "$root" <<'PY'
import os, subprocess, sys
glint, work, level, root = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(root, "bench"))
from mesh_scene import mesh_scene_args
triangles = lambda L: 20 * 4 ** L
def peak_kb(mesh):
    p = subprocess.Popen([glint, "simulate"] + mesh_scene_args(root, os.path.join(work, mesh)) +
                         ["--model", "raytrace", "--set", "simulation.samples=2000", "--out", os.path.join(work, "out"), "--threads", "1"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)  # this child's own peak RSS (kB on Linux)
    err = p.stderr.read().decode()
    if status != 0:
        sys.exit(f"mesh_memory: glint simulate failed on {mesh}: {err}")
    return usage.ru_maxrss
worst = 0.0
for fmt in ("glb", "ply", "obj"):
    small, big = peak_kb(f"small.{fmt}"), peak_kb(f"big.{fmt}")
    per = (big - small) * 1024 / (triangles(level) - triangles(1))
    worst = max(worst, per)
    print(f"mesh_memory: {fmt:4s} {triangles(level):8d} triangles: peak RSS {big / 1024:7.1f} MB "
          f"(80 triangles: {small / 1024:5.1f} MB) -> {per:6.1f} bytes/triangle")
print(f"mesh_bytes_per_triangle {worst:.1f}  (the worst of glb, ply and obj)")
print("mesh_memory: target (<= 150 bytes/triangle):", "met" if worst <= 150 else "NOT met")
PY
