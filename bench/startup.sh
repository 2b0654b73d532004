#!/usr/bin/env bash
# Start-up cost of a command that draws nothing: wall time (median of N runs) and peak RSS
# of `glint check scenes/mouse4.toml`, beside the same process forced to map the OpenGL and
# assimp plugins' libraries up front (LD_PRELOAD of libOSMesa and libassimp: what every
# command paid when render/ and scenes/ linked them directly), and /bin/true (the cost of
# starting any process). Targets: <= 30 ms and <= 20 MB on this machine.
# Usage: bench/startup.sh [BUILD_DIR] [N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
n="${2:-30}"
glint="$build/app/glint"
scene="$root/scenes/mouse4.toml"
lib() { ldd "$1" | awk -v n="$2" '$1 ~ n { print $3; exit }'; }
osmesa=$(lib "$build/render/libglint_render_gl.so" libOSMesa)
assimp=$(lib "$build/scenes/libglint_scenes_assimp.so" libassimp)
/usr/bin/python3 - "$n" "$glint" "$scene" "$osmesa:$assimp" <<'PY'
import os, resource, subprocess, sys, time
n, glint, scene, preload = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
def run(cmd, env=None):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, check=True)
        times.append(time.perf_counter() - t)
    times.sort()
    # Peak RSS of one more run, measured alone (children's rusage is a running maximum).
    r = subprocess.run(["/usr/bin/time", "-f", "%M"] + cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, check=True)
    return times[n // 2], int(r.stderr.split()[-1]) / 1024
eager = dict(os.environ, LD_PRELOAD=preload)
rows = [("glint check mouse4", run([glint, "check", scene])),
        ("glint check mouse4, OSMesa+assimp preloaded", run([glint, "check", scene], eager)),
        ("/bin/true", run(["/bin/true"]))]
for name, (t, m) in rows:
    print(f"startup: {name:45s} {1000 * t:7.1f} ms {m:7.1f} MB")
t, m = rows[0][1]
te, me = rows[1][1]
print(f"startup_ms {1000 * t:.1f}\nstartup_mb {m:.1f}\nstartup_speedup_vs_eager {te / t:.2f}")
print("startup: targets (<= 30 ms, <= 20 MB):", "met" if t <= 0.030 and m <= 20 else "NOT met")
PY
