#!/usr/bin/env python3
"""Coverage of glint's 95 % intervals on a scene: N seeds of `glint simulate --model raytrace`
at SAMPLES samples per emitter against one reference run of REF samples (seed 999), counting
the pairs whose power +- 1.96 sqrt(stderr^2 + stderr_ref^2) holds the reference. Honest
standard errors give about 95 % (1600 intervals of a 4-sensor scene: binomial spread 0.5 %).

    bench/coverage.py GLINT_EXE SCENE [SAMPLES [REF [SEEDS [SAMPLER]]]]
      (defaults: 20000, 3000000, 100, the scene's simulation.sampler)
"""
import csv
import math
import subprocess
import sys
import tempfile


def run(glint, scene, seed, samples, sampler):
    with tempfile.TemporaryDirectory() as d:
        cmd = [glint, "simulate", scene, "--model", "raytrace", "--set", f"simulation.seed={seed}", "--set",
               f"simulation.samples={samples}", "--out", d, "--quiet"]
        if sampler:
            cmd += ["--set", f'simulation.sampler="{sampler}"']
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        with open(f"{d}/measurements.csv", newline="") as f:
            return [(float(r["power"]), float(r["stderr"])) for r in csv.DictReader(f)]


def main():
    glint, scene = sys.argv[1], sys.argv[2]
    samples = int(sys.argv[3]) if len(sys.argv) > 3 else 20000
    ref_samples = int(sys.argv[4]) if len(sys.argv) > 4 else 3000000
    seeds = int(sys.argv[5]) if len(sys.argv) > 5 else 100
    sampler = sys.argv[6] if len(sys.argv) > 6 else ""
    ref = run(glint, scene, 999, ref_samples, sampler)
    covered = total = 0
    for seed in range(1, seeds + 1):
        for (p, e), (q, f) in zip(run(glint, scene, seed, samples, sampler), ref):
            if f <= 0:
                continue  # a deterministic pair
            total += 1
            covered += abs(p - q) <= 1.96 * math.hypot(e, f)
    print(f"coverage {100 * covered / max(total, 1):.2f} % of {total} intervals ({scene}, {samples} samples, {seeds} seeds,"
          f" reference {ref_samples} samples)")


if __name__ == "__main__":
    main()
