#!/usr/bin/env python3
"""The numpy peer of `glint localize --methods trilateration`: what a careful numpy user
writes for the same job on the same file. It reads measurements.csv with np.loadtxt (the
numeric columns; the pair of each row from the row order, checked against the names of the
first position's rows), solves linearised trilateration on the self pairs for every position
at once (../shared/papers/002 eqs. 0.3-0.11: stacked least squares in the sensor plane, gain
unknown) and writes position,x,y,z,scale,true_x,true_y,true_z,error with np.savetxt.

Usage: localize_peer.py SCENE_TOML MEASUREMENTS_CSV OUT_CSV
The scene's [[sensors]] (name, position in its `units`), all in one plane z = const.
"""
import sys
import tomllib

import numpy as np


UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


def main(scene_toml, measurements, out):
    with open(scene_toml, "rb") as f:
        scene = tomllib.load(f)
    names = [x["name"] for x in scene["sensors"]]
    s = np.asarray([x["position"] for x in scene["sensors"]], dtype=float) * UNITS[scene.get("units", "m")]
    n = len(names)
    with open(measurements) as f:
        header = f.readline().strip().split(",")
        first = [f.readline().strip().split(",") for _ in range(n * n)]
    col = {name: i for i, name in enumerate(header)}
    pairs = [(names.index(r[col["emitter"]]), names.index(r[col["receiver"]])) for r in first]
    self_rows = [k for k, (e, r) in enumerate(pairs) if e == r]
    order = [pairs[k][0] for k in self_rows]
    use = (col["position"], col["x"], col["y"], col["z"], col["power"])
    data = np.loadtxt(measurements, delimiter=",", skiprows=1, usecols=use)
    rows = data.reshape(-1, n * n, len(use))
    # The row order must repeat the first position's pairs (the peer's one assumption).
    positions = rows[:, 0, 0]
    assert np.all(rows[:, :, 0] == positions[:, None]), "rows are not grouped by position"
    truth = rows[:, 0, 1:4]
    w = rows[:, self_rows, 4] ** -0.5                 # w_ii = P_ii^(-1/2): d_i = c w_ii / 2
    sp = s[order, :2] - s[order, :2].mean(axis=0)       # sensor plane coordinates
    z0 = s[0, 2]
    last = len(order) - 1
    A = np.empty((len(positions), last, 3))
    A[:, :, 0] = 2 * (sp[:last, 0] - sp[last, 0])
    A[:, :, 1] = 2 * (sp[:last, 1] - sp[last, 1])
    A[:, :, 2] = (w[:, :last] ** 2 - w[:, last:] ** 2) / 4
    b = np.broadcast_to((sp[:last] ** 2).sum(axis=1) - (sp[last] ** 2).sum(), (len(positions), last))
    AtA = np.einsum("nki,nkj->nij", A, A)
    Atb = np.einsum("nki,nk->ni", A, b)
    x = np.linalg.solve(AtA, Atb[:, :, None])[:, :, 0]
    u = x[:, 2]
    pxy = x[:, :2]
    z2 = (u[:, None] * w ** 2 / 4 - ((pxy[:, None, :] - sp[None, :, :]) ** 2).sum(axis=2)).mean(axis=1)
    est = np.empty((len(positions), 3))
    est[:, :2] = pxy + s[order, :2].mean(axis=0)
    est[:, 2] = z0 + np.sqrt(np.maximum(z2, 0))
    err = np.linalg.norm(est - truth, axis=1)
    table = np.column_stack([positions, est, u, truth, err])
    np.savetxt(out, table, fmt=["%d"] + ["%.15g"] * 8, delimiter=",",
               header="position,x,y,z,scale,true_x,true_y,true_z,error", comments="")


if __name__ == "__main__":
    main(*sys.argv[1:4])
