#!/usr/bin/env python3
"""import glint against its baselines, measured in the same run on the same work:

1. simulate: Python's Scene.simulate + Simulation.to_csv on the hand sweep against the
   `glint simulate` command writing the same file (the command's wall time: start-up, trace,
   file). Target: Python within 5 % of the command.
2. localize: glint.localize of 10^5 positions from numpy (each closed form, one thread,
   conversions in and out included) against the C++ batch studies::localizeArrays on the
   same arrays (glint_bench's BM_LocalizeArrays). Target: within 20 %.

Usage: PYTHONPATH=build/python /usr/bin/python3 bench/python_bench.py [BUILD_DIR]
Prints one line per measurement and `ratio` lines; exits 1 when a target is missed.
"""

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import glint

ROOT = Path(__file__).resolve().parents[1]
BUILD = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "build"
GLINT = BUILD / "app" / "glint"
BENCH = BUILD / "bench" / "glint_bench"
HAND = str(ROOT / "scenes" / "hand-left.toml")
SAMPLES = 120000
REPEATS = 3


def simulate_ratio():
    scene = glint.Scene.load(HAND, overrides={"simulation.samples": SAMPLES})
    cli, py = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(REPEATS):  # alternate, so that drift of the machine hits both
            t0 = time.perf_counter()
            subprocess.run([GLINT, "simulate", HAND, "--model", "raytrace", "--set", f"simulation.samples={SAMPLES}",
                            "--out", f"{tmp}/cli", "--quiet"], check=True, capture_output=True)
            cli.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            scene.simulate(model="raytrace").to_csv(f"{tmp}/py.csv")
            py.append(time.perf_counter() - t0)
        same = Path(f"{tmp}/py.csv").read_bytes() == Path(f"{tmp}/cli/measurements.csv").read_bytes()
    c, p = statistics.median(cli), statistics.median(py)
    print(f"simulate hand ({len(scene.positions)} positions x {SAMPLES} samples): glint simulate {c:.3f} s, "
          f"Python {p:.3f} s (median of {REPEATS}), same bytes: {same}")
    print(f"ratio simulate_python_over_cli {p / c:.3f}")
    return p / c <= 1.05 and same


def localize_ratios():
    out = subprocess.run([BENCH, "--benchmark_filter=BM_LocalizeArrays", "--benchmark_format=json",
                          "--benchmark_repetitions=3", "--benchmark_report_aggregates_only=true"],
                         check=True, capture_output=True, text=True).stdout
    cpp = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            cpp[b["label"]] = b["real_time"] / 1e3  # ms -> s
    scene = glint.Scene.load(ROOT / "scenes" / "mouse4.toml", overrides={
        "positions.grid": {"min": [1.0, 1.0, 1.0], "max": [11.0, 11.0, 8.0], "steps": [50, 50, 40]}})
    sim = scene.simulate()
    ok = True
    for method, t_cpp in cpp.items():
        times = []
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            est = glint.localize(scene, sim.power, sim.stderr, method=method, threads=1)
            times.append(time.perf_counter() - t0)
        t_py = statistics.median(times)
        print(f"localize {len(sim.power)} positions, {method}: C++ batch {t_cpp:.3f} s, glint.localize {t_py:.3f} s "
              f"({int(est.ok.sum())} ok)")
        print(f"ratio localize_{method}_python_over_cpp {t_py / t_cpp:.3f}")
        ok = ok and t_py / t_cpp <= 1.20
    return ok


if __name__ == "__main__":
    good = simulate_ratio()
    good = localize_ratios() and good
    sys.exit(0 if good else 1)
