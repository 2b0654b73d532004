#!/usr/bin/env bash
# `glint localize` end to end against its numpy peer (bench/localize_peer.py) on the same
# file, in the same run: 10^5 positions of mouse4 (ideal-sum, 1.6 million rows, 144 MB), the
# trilateration method, read + solve + write. Prints the median wall time of each over N runs,
# checks that the two agree on every position (1e-9 m), and the ratio peer / glint.
# Target: >= 3 (glint at least three times faster than the vectorised numpy peer).
# Usage: bench/localize.sh [BUILD_DIR] [N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
n="${2:-5}"
glint="$build/app/glint"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$glint" simulate "$root/scenes/mouse4.toml" --model ideal-sum --quiet --out "$tmp/sim" \
  --set 'positions.grid={ min = [1.0, 1.0, 2.0], max = [9.0, 9.0, 10.0], steps = [50, 50, 40] }' >/dev/null
/usr/bin/python3 - "$n" "$glint" "$root" "$tmp" <<'PY'
import subprocess, sys, time
import numpy as np
n, glint, root, tmp = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
scene, meas = f"{root}/scenes/mouse4.toml", f"{tmp}/sim/measurements.csv"
def median(cmd):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    return sorted(times)[n // 2]
runs = {
    "glint localize (all threads)": [glint, "localize", scene, "--measurements", meas, "--methods", "trilateration", "--out", f"{tmp}/g.csv"],
    "glint localize --threads 1": [glint, "localize", scene, "--measurements", meas, "--methods", "trilateration", "--threads", "1",
                                   "--out", f"{tmp}/g1.csv"],
    "numpy peer (loadtxt, stacked lstsq, savetxt)": ["/usr/bin/python3", f"{root}/bench/localize_peer.py", scene, meas, f"{tmp}/p.csv"],
}
t = {name: median(cmd) for name, cmd in runs.items()}
for name, s in t.items():
    print(f"localize: {name:46s} {s:7.3f} s")
g = np.genfromtxt(f"{tmp}/g.csv", delimiter=",", skip_header=1, usecols=(0, 3, 4, 5))
p = np.loadtxt(f"{tmp}/p.csv", delimiter=",", skiprows=1, usecols=(0, 1, 2, 3))
assert np.array_equal(g[:, 0], p[:, 0]), "different positions"
diff = np.abs(g[:, 1:] - p[:, 1:]).max()
print(f"localize: {len(g)} positions, max |glint - peer| = {diff:.2e} m")
assert diff < 1e-9, "glint and the peer disagree"
peer = t["numpy peer (loadtxt, stacked lstsq, savetxt)"]
print(f"localize_speedup_vs_numpy {peer / t['glint localize (all threads)']:.2f}")
print(f"localize_speedup_vs_numpy_1thread {peer / t['glint localize --threads 1']:.2f}")
print("localize: target (>= 3x the numpy peer):", "met" if peer / t["glint localize (all threads)"] >= 3 else "NOT met")
PY
