#!/usr/bin/env python3
"""A custom study in Python (docs/python.md): the left hand above 000's four sensors, swept in
height; how far do maximum likelihood and Selig's closed form, both assuming the ideal sum
model of 000 eq. 1, land from the hand's reference point?

    PYTHONPATH=build/python /usr/bin/python3 python/examples/hand_height.py [--samples N] [--out FIG.png]
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt
import numpy as np

import glint

parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].replace("\n", " "))
# The shipped scene, found from this file, so the example runs from any folder.
parser.add_argument("--scene", help="the scene file (default: the shipped scenes/hand-left.toml)", default=os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scenes", "hand-left.toml")))
parser.add_argument("--samples", type=int, default=20000, help="Monte Carlo samples per emitter and height")
parser.add_argument("--heights", type=int, default=11, help="heights from 6 to 16 cm")
parser.add_argument("--out", default="hand-height.png", help="the figure (PNG)")
args = parser.parse_args()

# The scene file, with the sweep replaced by a column of heights (cm, the file's unit).
heights_cm = np.linspace(6.0, 16.0, args.heights)
scene = glint.Scene.load(args.scene, overrides={
    "positions": {"list": [[5.5, 6.0, float(h)] for h in heights_cm]},
    "simulation.model": "raytrace",
    "simulation.samples": args.samples,
})
print(scene, "-", scene.object["shape"], scene.object["mesh"], "-", ", ".join(scene.check()) or "no warnings")

# Ray-trace every pair at every height: (positions, emitters, receivers) arrays in W.
sim = scene.simulate()
print(f"traced {sim.power.shape[0]} heights x {sim.power.shape[1]}^2 pairs in {sim.seconds:.2f} s; "
      f"energy budget closes to {sim.energy_budget['relative_closure']:.1e}")

# Localise with the gain unknown, as a sensor would; errors against the reference point.
estimates = glint.localize(scene, sim.power, sim.stderr, method=["ml", "selig"])
print(f"{'height (cm)':>11}  " + "  ".join(f"{m + ' error (mm)':>16}" for m in estimates))
errors = {m: np.linalg.norm(e.position - sim.positions, axis=1) * 1e3 for m, e in estimates.items()}
for i, h in enumerate(heights_cm):
    print(f"{h:11.1f}  " + "  ".join(f"{errors[m][i]:16.2f}" if estimates[m].ok[i] else f"{estimates[m].status[i]:>16}"
                                     for m in estimates))

fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=150)
for m, e in errors.items():
    ax.plot(heights_cm, e, "o-", label=f"{m} (ideal sum model, gain unknown)")
ax.set_xlabel("height of the hand's reference point (cm)")
ax.set_ylabel("position error (mm)")
ax.set_title(f"Left hand above four sensors, {args.samples} samples per emitter")
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(args.out)
print("figure ->", args.out)
