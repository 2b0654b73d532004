#!/usr/bin/env python3
"""Writes scenes/brdf/phong-k10.csv: a measured-style BRDF table (docs/scene-format.md,
"Measured BRDFs") tabulated from the normalised Phong lobe of Lafortune & Willems (1994),
f = rho (k + 2) / (2 pi) cos^k(alpha), alpha = angle(wo, mirror(wi)), here rho = 0.6, k = 10.
Standard library only; written independently of glint's C++ Phong, which a test compares
it with. Usage: scripts/make-brdf-table.py [OUT]"""
import math
import sys

RHO, K = 0.6, 10.0
out = sys.argv[1] if len(sys.argv) > 1 else "scenes/brdf/phong-k10.csv"
with open(out, "w") as f:
    f.write(f"# Phong BRDF rho = {RHO}, k = {K:g} (scripts/make-brdf-table.py); angles in degrees, brdf in 1/sr\n")
    f.write("theta_in,theta_out,phi_diff,brdf\n")
    for ti in range(0, 91, 5):
        for to in range(0, 91, 5):
            for pd in range(0, 181, 10):
                a, b, p = math.radians(ti), math.radians(to), math.radians(pd)
                # wi = (sin a, 0, cos a), wo = (sin b cos p, sin b sin p, cos b), mirror(wi) = (-sin a, 0, cos a)
                c = math.cos(a) * math.cos(b) - math.sin(a) * math.sin(b) * math.cos(p)
                v = RHO * (K + 2) / (2 * math.pi) * max(c, 0.0) ** K
                f.write(f"{ti},{to},{pd},{v:.17g}\n")
