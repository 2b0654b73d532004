#!/usr/bin/env python3
"""Makes scenes/recorded/mouse4-board.csv, the example of readings recorded on a real board
(docs/measurements.md): the [noise] reading (the `measured` column) of scenes/mouse4-board.toml
at its eight positions, turned into the counts of its [readout] ADC (rounded, full scale at
saturation_counts), with the channel F3 -> F2 dead (its rows missing), only the four columns
a board logs, rows shuffled. Deterministic: the same glint gives the same bytes.

    scripts/make-recorded.py GLINT_EXE [OUT]      (OUT: scenes/recorded/mouse4-board.csv)
"""
import csv
import os
import random
import subprocess
import sys
import tempfile

OFFSET, WATTS_PER_COUNT, FULL_SCALE = 200, 5e-13, 65535  # scenes/mouse4-board.toml [readout]
DEAD = ("F3", "F2")


def main():
    glint = sys.argv[1]
    src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(src, "scenes", "recorded", "mouse4-board.csv")
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([glint, "simulate", os.path.join(src, "scenes", "mouse4-board.toml"), "--out", tmp, "--quiet"],
                       check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(tmp, "measurements.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
    records = []
    for r in rows:
        if (r["emitter"], r["receiver"]) == DEAD:
            continue
        counts = min(FULL_SCALE, max(0, round(float(r["measured"]) / WATTS_PER_COUNT + OFFSET)))
        records.append((r["position"], r["emitter"], r["receiver"], str(counts)))
    random.Random(1).shuffle(records)
    with open(out, "w", newline="") as f:
        f.write("position,emitter,receiver,power\n")
        for rec in records:
            f.write(",".join(rec) + "\n")
    print(f"{len(records)} readings -> {out}")


if __name__ == "__main__":
    main()
