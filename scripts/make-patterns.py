#!/usr/bin/env python3
"""Makes the two example datasheet patterns in scenes/patterns/ (docs/scene-format.md,
"pattern"): made by the project from models, not downloaded.

- led-narrow-20deg.csv: a narrow LED, 20 deg full width at half maximum, as a Gaussian beam
  I(theta) = exp(-ln 2 (theta / 10 deg)^2), every 1 deg to 40 deg (then 0: the LED's lens
  cuts it off; the beam is 2^-16 = 1.5e-5 there).
- photodiode-wide.csv: a wide photodiode, cos^1.2 (a flat diode slightly darker at grazing
  incidence than its projected area), every 5 deg to 90 deg.

    scripts/make-patterns.py [OUT_DIR]      (OUT_DIR: scenes/patterns)
"""
import math
import os
import sys


def write(path, rows):
    with open(path, "w", newline="") as f:
        f.write("angle_deg,value\n")
        for a, v in rows:
            f.write(f"{a:g},{v:.10g}\n")
    print(f"{len(rows)} rows -> {path}")


def main():
    src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(src, "scenes", "patterns")
    os.makedirs(out, exist_ok=True)
    write(os.path.join(out, "led-narrow-20deg.csv"),
          [(a, math.exp(-math.log(2.0) * (a / 10.0) ** 2)) for a in range(0, 41)])
    write(os.path.join(out, "photodiode-wide.csv"),
          [(a, 0.0 if a == 90 else math.cos(math.radians(a)) ** 1.2) for a in range(0, 91, 5)])


if __name__ == "__main__":
    main()
