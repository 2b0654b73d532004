"""import glint against the glint command line: the same bytes, the same numbers, the same
errors (run by ctest with PYTHONPATH at the build's python/ and GLINT_EXE, GLINT_SOURCE_DIR set)."""

import csv
import errno
import fcntl
import json
import math
import os
import subprocess
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import glint

SRC = Path(os.environ.get("GLINT_SOURCE_DIR", Path(__file__).resolve().parents[2]))
EXE = os.environ.get("GLINT_EXE", str(SRC / "build" / "app" / "glint"))
MOUSE4 = str(SRC / "scenes" / "mouse4.toml")
LAMBERT = str(SRC / "scenes" / "mouse4-lambert.toml")
HAND = str(SRC / "scenes" / "hand-left.toml")
GRID = "positions.grid={ min = [2.0, 2.0, 1.0], max = [9.0, 9.0, 6.0], steps = [4, 4, 3] }"


def cli(*args, cwd=None):
    r = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, cwd=cwd)
    return r


def run_ok(*args, cwd=None):
    r = cli(*args, cwd=cwd)
    assert r.returncode == 0, r.stderr
    return r


@pytest.mark.parametrize("scene,overrides,model", [
    (MOUSE4, [], None),
    (MOUSE4, [], "raytrace"),
    (MOUSE4, [GRID], "ideal-product"),
    (LAMBERT, ["simulation.samples=3000"], "raytrace"),
    (HAND, ["simulation.samples=2000"], "raytrace"),
])
def test_simulate_to_csv_gives_the_bytes_of_glint_simulate(tmp_path, scene, overrides, model):
    args = ["simulate", scene, "--out", tmp_path / "cli", "--quiet"]
    for o in overrides:
        args += ["--set", o]
    if model:
        args += ["--model", model]
    run_ok(*args)
    sim = glint.Scene.load(scene, overrides=overrides).simulate(model=model)
    sim.to_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli" / "measurements.csv").read_bytes()
    n = len(glint.Scene.load(scene).sensor_names)
    assert sim.power.shape == (len(sim.positions), n, n) and sim.power.dtype == np.float64
    assert sim.stderr.shape == sim.power.shape
    meta = json.loads((tmp_path / "cli" / "meta.json").read_text())
    if sim.energy_budget is not None:
        assert sim.energy_budget["emitted_W"] == meta["energy_budget"]["emitted_W"]
        assert sim.energy_budget["detected_W"] == meta["energy_budget"]["detected_W"]
        assert sum(sim.energy_budget["non_finite_samples"]) == meta["non_finite_samples"]["total"] == 0
    # The samples drawn: meta.json's record, every run at the budget (no target error here).
    if model == "raytrace":
        used = meta["samples_used"]
        if sim.samples_used is None:
            assert used is None and scene == MOUSE4  # the mirror ball alone: deterministic terms only
        else:
            assert {k: used[k] for k in ("runs", "total", "min", "max")} == sim.samples_used
            assert used["min"] == used["max"] == sim.samples and used["total"] == used["runs"] * sim.samples
            assert used["runs"] == len(sim.positions) * n
    else:
        assert "samples_used" not in meta and sim.samples_used is None
    if scene == LAMBERT:
        assert sim.measured is not None and np.all(np.isfinite(sim.measured))


def test_overrides_as_python_values_or_set_strings():
    a = glint.Scene.load(MOUSE4, overrides={"object.radius": 0.3, "object.position": [7.0, 8.0, 4.0],
                                            "simulation.model": "raytrace", "simulation.seed": 7})
    b = glint.Scene.load(MOUSE4, overrides=["object.radius=0.3", "object.position=[7.0,8.0,4.0]",
                                            "simulation.model=raytrace", "simulation.seed=7"])
    assert a.object["radius_m"] == pytest.approx(0.003) and a.object["radius_m"] == b.object["radius_m"]
    np.testing.assert_array_equal(a.object["position_m"], b.object["position_m"])
    assert a.simulation == b.simulation and a.simulation["seed"] == 7
    assert a.simulation["sampler"] == "sobol"
    assert glint.Scene.load(MOUSE4, overrides={"simulation.sampler": "independent"}).simulation["sampler"] == "independent"
    np.testing.assert_array_equal(a.positions, [[0.07, 0.08, 0.04]])
    assert a.units == "cm" and a.sensor_names == ["F1", "F2", "F3", "F4"]
    s = glint.Scene.from_toml(Path(MOUSE4).read_text(), path=MOUSE4)
    np.testing.assert_array_equal(s.positions, glint.Scene.load(MOUSE4).positions)


def read_measurements(path, names):
    rows = list(csv.DictReader(open(path)))
    idx = {n: i for i, n in enumerate(names)}
    positions = sorted({int(r["position"]) for r in rows})
    n = len(names)
    power = np.full((len(positions), n, n), np.nan)
    stderr = np.zeros_like(power)
    for r in rows:
        i, e, q = positions.index(int(r["position"])), idx[r["emitter"]], idx[r["receiver"]]
        power[i, e, q] = float(r["power"])
        stderr[i, e, q] = float(r["stderr"])
    return power, stderr


def g15(v):
    return "" if not np.isfinite(v) else "%.15g" % v


def test_localize_on_arrays_equals_glint_localize(tmp_path):
    run_ok("simulate", MOUSE4, "--set", GRID, "--model", "raytrace", "--out", tmp_path, "--quiet")
    run_ok("localize", MOUSE4, "--set", GRID, "--measurements", tmp_path / "measurements.csv", "--out", tmp_path / "est.csv")
    scene = glint.Scene.load(MOUSE4, overrides=[GRID])
    power, stderr = read_measurements(tmp_path / "measurements.csv", scene.sensor_names)
    est = glint.localize(scene, power, stderr, method="all")
    rows = list(csv.DictReader(open(tmp_path / "est.csv")))
    assert len(rows) == len(power) * len(est)
    for r in rows:
        e = est[r["method"]]
        i = int(r["position"])
        assert e.status[i] == r["status"]
        assert [g15(v) for v in e.position[i]] == [r["x"], r["y"], r["z"]]
        assert g15(e.residual[i]) == r["residual"] and g15(e.scale[i]) == r["scale"]
    position, status, residual = est["ml"]  # unpacks as arrays
    assert position is est["ml"].position and est["ml"]["status"] is status and est["ml"]["residuals"] is residual
    one = glint.localize(scene, power[0], stderr[0], method="ml", threads=1)
    assert one.position.shape == (1, 3) and one.status[0] == est["ml"].status[0]
    np.testing.assert_array_equal(one.position[0], est["ml"].position[0])
    # Why a position is not ok: notes, by position index (estimates.csv has the status only).
    for e in est.values():
        assert sorted(e.notes) == [i for i in range(len(power)) if e.status[i] != "ok"]
    closed = glint.localize(scene, power[:2], method="spheroid", model="product")
    assert list(closed.status) == ["unsupported"] * 2
    assert closed.notes == {0: "the closed forms assume the sum model", 1: "the closed forms assume the sum model"}
    few = power[:1].copy()
    few[0, 1:, :] = np.nan  # one reading left (F1 -> F1) for ml's four unknowns
    few[0, 0, 1:] = np.nan
    assert glint.localize(scene, few, method="ml").notes == {0: "too few usable pairs for ml"}


def test_estimates_in_the_arrays_plane_are_marked_and_warned_as_on_the_command_line(tmp_path):
    small = "gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [2, 2, 2] }"
    scene = glint.Scene.load(LAMBERT, overrides=["simulation.samples=2000", small, "positions.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [2, 2, 2] }"])
    sim = scene.simulate()
    with pytest.warns(RuntimeWarning, match=r"^ml: \d+ of its 8 estimates lie in the array's plane"):
        est = glint.localize(scene, sim.power, sim.stderr, method=["ml", "selig"])
    ml = est["ml"]
    assert ml.in_plane.dtype == bool and ml.in_plane.any() and not est["selig"].in_plane.any()
    np.testing.assert_array_less(np.abs(ml.position[ml.in_plane, 2]), 1e-6 * 0.1)
    assert not ml.in_plane[~ml.ok].any()
    sim.to_csv(tmp_path / "m.csv")
    r = run_ok("localize", LAMBERT, "--set", "positions.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [2, 2, 2] }",
               "--measurements", tmp_path / "m.csv", "--methods", "ml,selig", "--out", tmp_path / "e.csv")
    assert f"warning: ml: {int(ml.in_plane.sum())} of its {int(ml.ok.sum())} estimates lie in the array's plane" in r.stderr
    with pytest.warns(RuntimeWarning, match=r"gap: ok estimates in the array's plane .*ml \(raytrace, sum\)"):
        glint.gap(scene, methods=["ml", "selig"], models=["sum"])
    # An ideal sweep has none: no warning.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m4 = glint.Scene.load(MOUSE4)
        glint.localize(m4, m4.simulate().power, method="all")


def test_calibrated_estimates_on_the_box_faces_are_marked_and_warned_as_on_the_command_line(tmp_path):
    box = "calibration.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [3, 3, 2] }"
    sweep = "positions.list=[[4.5, 4.5, 3.5], [4.5, 4.5, 6.5]]"  # a cell centre, and 2.5 cm above the box
    scene = glint.Scene.load(MOUSE4, overrides=[box, sweep])
    model = glint.calibrate(scene)
    model.save(tmp_path / "model.json")
    sim = scene.simulate(model="raytrace")
    with pytest.warns(RuntimeWarning, match=r"^calibrated: 1 of its 2 estimates lie on a face of the calibrated box \(x 0.04 .. 0.06"):
        est = glint.localize(scene, sim.power, sim.stderr, model=model)
    assert est.on_box_face.dtype == bool and est.on_box_face.tolist() == [False, True]
    assert est.position[1, 2] == pytest.approx(0.04, abs=1e-12)
    sim.to_csv(tmp_path / "m.csv")
    r = run_ok("localize", MOUSE4, "--set", box, "--set", sweep, "--measurements", tmp_path / "m.csv", "--model",
               tmp_path / "model.json", "--out", tmp_path / "e.csv")
    line = next(l for l in r.stderr.splitlines() if "calibrated box" in l)
    assert line.startswith("warning: calibrated: 1 of its 2 estimates lie on a face of the calibrated box")
    # The ideal laws' estimates are never marked.
    assert not glint.localize(scene, sim.power, sim.stderr, method="selig").on_box_face.any()


def test_gap_equals_the_summary_json_of_glint_gap(tmp_path):
    r = run_ok("calibrate", MOUSE4, "--out", tmp_path / "model.json", "--quiet")
    run_ok("gap", MOUSE4, "--out", tmp_path / "gap", "--calibrated", tmp_path / "model.json", "--quiet")
    scene = glint.Scene.load(MOUSE4)
    model = glint.calibrate(scene)
    assert model.json() == (tmp_path / "model.json").read_text()
    # The model's error off its nodes: the file's rel_model_error, per pair.
    pairs = json.loads(model.json())["pairs"]
    err = model.model_error
    assert err.shape == (4, 4) and (err > 0).all()
    assert err.ravel().tolist() == [p["rel_model_error"] for p in pairs]
    assert glint.CalibratedModel.load(tmp_path / "model.json").model_error.tolist() == err.tolist()
    worst = np.unravel_index(np.argmax(err), err.shape)
    names = model.sensor_names
    assert (f"calibrate: model error beyond the Monte Carlo (52 held-out positions): RMS {np.sqrt(np.mean(err ** 2)):.3g}, "
            f"largest {err.max():.3g} ({names[worst[0]]}->{names[worst[1]]}) in ln P over the usable pairs") in r.stdout
    r = glint.gap(scene, calibrated=str(tmp_path / "model.json"))
    assert r.summary == json.loads((tmp_path / "gap" / "summary.json").read_text())
    array, summary = r
    assert summary == r.summary and r["entries"] == summary["entries"]
    npy = np.load(tmp_path / "gap" / "gap.npy")
    np.testing.assert_array_equal(r.array, npy)
    assert r.array.shape == (len(r.positions), len(r.inputs), len(r.models), len(r.methods), len(r.fields))
    r.write(tmp_path / "py")
    for f in ["gap.csv", "gap.npy", "pairs.csv", "summary.json", "summary.md"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "gap" / f).read_bytes(), f


def test_crlb_and_layout_equal_the_command_line(tmp_path):
    run_ok("crlb", MOUSE4, "--set", GRID, "--out", tmp_path / "crlb.csv")
    scene = glint.Scene.load(MOUSE4, overrides=[GRID])
    c = glint.crlb(scene)
    rows = list(csv.DictReader(open(tmp_path / "crlb.csv")))
    assert [r["sqrt_trace"] for r in rows] == [g15(v) for v in c["sqrt_trace"]]
    assert c["cov"].shape == (len(rows), 3, 3)
    # Where the Fisher matrix is singular (1led-4pd's mirror planes, the gain unknown) the
    # bound is missing with its reason, and the GDOP, which the geometry alone fixes, is not.
    one = "scenes/1led-4pd.toml"
    on_planes = "positions={list=[[0.0, 0.8, 3.0], [0.5, 0.0, 3.0], [0.5, 0.8, 3.0]]}"
    run_ok("crlb", SRC / one, "--set", on_planes, "--out", tmp_path / "planes.csv")
    rows = list(csv.DictReader(open(tmp_path / "planes.csv")))
    c = glint.crlb(glint.Scene.load(SRC / one, overrides=[on_planes]))
    assert [r["gdop"] for r in rows] == [g15(v) for v in c["gdop"]]
    assert [r["note"] for r in rows] == list(c["note"])
    assert list(c["ok"]) == [False, False, True] and rows[0]["note"].startswith("singular Fisher matrix")
    assert all(r["sqrt_trace"] == "" for r in rows[:2]) and np.isnan(c["sqrt_trace"][:2]).all()
    # Below the sensors' plane no object can be: no bound, no GDOP, and the reason.
    below = glint.crlb(scene, positions=[[0.05, 0.05, 0.04], [0.05, 0.05, -0.04], [0.05, 0.05, 0.0]])
    assert list(below["ok"]) == [True, False, False]
    assert np.isfinite(below["gdop"][0]) and np.isnan(below["gdop"][1:]).all()
    assert list(below["note"][1:]) == ["on or below the sensors' plane, where no object can be"] * 2
    run_ok("layout", "analyze", MOUSE4, "--out", tmp_path / "lay")
    lay = glint.layout_analyze(glint.Scene.load(MOUSE4), out=tmp_path / "lay2")
    np.testing.assert_array_equal(lay["measures"], np.load(tmp_path / "lay" / "layout.npy"))
    for f in ["centres.csv", "layout.csv", "layout.npy", "analysis.json"]:
        assert (tmp_path / "lay" / f).read_bytes() == (tmp_path / "lay2" / f).read_bytes(), f


def test_crlb_against_a_calibrated_model_at_the_scenes_noise_equals_the_command_line(tmp_path):
    sets = ["--set", "calibration.samples=2000", "--set", "calibration.grid.steps=[4,4,3]"]
    run_ok("calibrate", LAMBERT, *sets, "--out", tmp_path / "model.json", "--quiet")
    grid = "positions.grid={ min = [4.0, 4.0, 3.0], max = [7.0, 8.0, 7.0], steps = [3, 3, 3] }"  # z = 7 cm: outside the box
    run_ok("crlb", LAMBERT, "--set", grid, "--model", tmp_path / "model.json", "--noise", "scene", "--out", tmp_path / "crlb.csv")
    scene = glint.Scene.load(LAMBERT, overrides=[grid])
    rows = list(csv.DictReader(open(tmp_path / "crlb.csv")))
    for model in (tmp_path / "model.json", glint.CalibratedModel.load(tmp_path / "model.json")):
        c = glint.crlb(scene, noise="scene", model=model)
        assert [r["sqrt_trace"] for r in rows] == [g15(v) for v in c["sqrt_trace"]]
        assert [r["note"] for r in rows] == list(c["note"])
    outside = c["positions"][:, 2] > 0.06 + 1e-12
    assert outside.sum() == 9 and not c["ok"][outside].any() and c["ok"][~outside].all()
    assert set(c["note"][outside]) == {"outside the calibrated box, where the model is not known"}
    # A model calibrated on another light: used, with a warning naming the table.
    with pytest.warns(RuntimeWarning, match=r"crlb: model was calibrated on a scene whose material differs from"):
        glint.crlb(glint.Scene.load(LAMBERT, overrides=[grid, "material.reflectance=0.3"]), noise="scene", model=tmp_path / "model.json")
    # Known gain: a smaller bound (one unknown fewer), as the Schur complement says.
    known = glint.crlb(scene, noise="scene", model=tmp_path / "model.json", gain="known")
    assert (known["sqrt_trace"][~outside] < c["sqrt_trace"][~outside]).all()
    with pytest.raises(glint.InputError, match=r"noise scene: .*mouse4.toml has no \[noise\] table"):
        glint.crlb(glint.Scene.load(MOUSE4), noise="scene")
    # Against an ideal model at the default gain the scene's noise bounds no real board: a warning,
    # as glint crlb prints; with the board's gain none.
    with pytest.warns(RuntimeWarning, match=r"crlb: the scene's \[noise\] on the ideal sum model at simulation.gain = 1 W m\^2"):
        glint.crlb(scene, noise="scene")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        glint.crlb(glint.Scene.load(LAMBERT, overrides=[grid, "simulation.gain=5e-11"]), noise="scene")


@pytest.mark.parametrize("show", [[], ["estimates", "curves"]])
def test_render_gives_the_pixels_of_glint_render(tmp_path, show):
    args = ["render", MOUSE4, "--out", tmp_path / "r.png", "--width", 320, "--height", 240]
    if show:
        args += ["--show", ",".join(show)]
    run_ok(*args)
    img = glint.render(glint.Scene.load(MOUSE4), 320, 240, show=show)
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    png = glint.read_png(str(tmp_path / "r.png"))
    np.testing.assert_array_equal(img, png[..., :3])


def test_bad_scenes_raise_input_error_with_the_location_of_the_cli(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(MOUSE4).read_text().replace("radius = 0.5", "radius = -1.0"))
    r = cli("check", bad)
    assert r.returncode == 2
    with pytest.raises(glint.InputError) as e:
        glint.Scene.load(bad)
    assert str(e.value) in r.stderr
    assert f"{bad}:" in str(e.value) and "object.radius" in str(e.value)
    line, col = str(e.value).split(f"{bad}:")[1].split(":")[:2]
    assert int(line) > 0 and int(col) > 0
    assert isinstance(e.value, ValueError)
    with pytest.raises(glint.InputError, match="unknown method"):
        glint.localize(glint.Scene.load(MOUSE4), np.ones((4, 4)), method="magic")
    with pytest.raises(glint.InputError, match="expected shape"):
        glint.localize(glint.Scene.load(MOUSE4), np.ones((3, 3)))
    with pytest.raises(glint.InputError, match="threads"):
        glint.localize(glint.Scene.load(MOUSE4), np.ones((4, 4)), threads=-1)
    with pytest.raises(glint.InputError, match="threads"):
        glint.Scene.load(MOUSE4).simulate(threads=-1)
    for not_a_count in (1.5, True, "2"):
        with pytest.raises(glint.InputError, match="threads"):
            glint.localize(glint.Scene.load(MOUSE4), np.ones((4, 4)), threads=not_a_count)
    # Python's errors name Python's arguments, not the command line's flags.
    with pytest.raises(glint.InputError, match=r"^model cubic: expected sum, product or a calibrated model file \(no such file\)$"):
        glint.localize(glint.Scene.load(MOUSE4), np.ones((4, 4)), model="cubic")
    for camera, message in (("eye=1,2", r"^camera eye=1,2: expected three"), ("eye=1,2,3 eye=1,2,4", r"^camera eye=1,2,4: eye is given twice"),
                            ({"fov": 200}, r"^camera fov=200: must be in"), ("zoom=2", r"^camera zoom=2: unknown key")):
        with pytest.raises(glint.InputError, match=message):
            glint.render(glint.Scene.load(MOUSE4), 64, 48, camera=camera)


def test_runtime_failures_are_oserror_with_the_errno(tmp_path):
    sim = glint.Scene.load(MOUSE4).simulate()
    # A folder that cannot be made (procfs takes no new entries, even from root).
    with pytest.raises(FileNotFoundError) as e:
        sim.to_csv("/proc/glint-test/m.csv")
    assert e.value.errno == errno.ENOENT and "/proc/glint-test" in str(e.value)
    # Another writer holds the file: the command line's exit 1, here BlockingIOError.
    fd = os.open(tmp_path / ".m.csv.glint.lock", os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.write(fd, b"4242\n")
        with pytest.raises(BlockingIOError, match=r"another glint run \(pid 4242\) is writing there"):
            sim.to_csv(tmp_path / "m.csv")
        assert not (tmp_path / "m.csv").exists()
    finally:
        os.close(fd)
    sim.to_csv(tmp_path / "m.csv")
    assert (tmp_path / "m.csv").read_text() == sim.csv()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.csv"]  # no temporary, no lock left


def test_localize_takes_the_standard_errors_the_measurement_reader_takes():
    scene = glint.Scene.load(MOUSE4)
    power = scene.simulate().power
    se = 0.01 * power
    se[0, 1, 2] = np.nan  # unknown: the empty stderr field of a measurement file
    assert glint.localize(scene, power, se).status[0] == "ok"
    for bad in (-1e-9, np.inf):
        se[0, 2, 3] = bad
        with pytest.raises(glint.InputError, match=r"stderr\[0, 2, 3\]: expected a non-negative standard error"):
            glint.localize(scene, power, se)
    with pytest.raises(glint.InputError, match=r"positions\[1\]: expected finite"):
        glint.crlb(glint.Scene.load(MOUSE4), positions=[[0.05, 0.04, 0.03], [0.05, np.nan, 0.03]])


def test_localize_weighs_by_the_scenes_noise_as_glint_localize_does(tmp_path):
    # noise="scene": each reading's sigma from the scene's [noise] at the reading, in
    # quadrature with stderr; the numbers of `glint localize --noise scene` on the same file.
    grid = "positions.grid={ min = [3.0, 3.0, 2.5], max = [8.0, 9.0, 6.0], steps = [4, 4, 2] }"
    sets = ["--set", grid, "--set", "simulation.gain=5e-11"]
    run_ok("simulate", LAMBERT, *sets, "--model", "ideal-sum", "--out", tmp_path, "--quiet")
    run_ok("localize", LAMBERT, *sets, "--measurements", tmp_path / "measurements.csv", "--column", "measured",
           "--noise", "scene", "--methods", "ml", "--out", tmp_path / "est.csv")
    scene = glint.Scene.load(LAMBERT, overrides=[grid, "simulation.gain=5e-11"])
    rows = list(csv.DictReader(open(tmp_path / "measurements.csv")))
    names = scene.sensor_names
    n = len(names)
    measured = np.full((32, n, n), np.nan)
    for r in rows:
        measured[int(r["position"]), names.index(r["emitter"]), names.index(r["receiver"])] = float(r["measured"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # in-plane estimates, counted as the CLI does
        est = glint.localize(scene, measured, method="ml", noise="scene")
        plain = glint.localize(scene, measured, method="ml")
    for r in csv.DictReader(open(tmp_path / "est.csv")):
        i = int(r["position"])
        assert est.status[i] == r["status"]
        assert [g15(v) for v in est.position[i]] == [r["x"], r["y"], r["z"]]
        assert g15(est.residual[i]) == r["residual"]
    assert np.isfinite(est.fit_p[est.ok]).all() and np.isnan(plain.fit_p).all()
    with pytest.raises(glint.InputError, match=r"noise scene: .*mouse4.toml has no \[noise\] table"):
        glint.localize(glint.Scene.load(MOUSE4), measured, method="ml", noise="scene")
    with pytest.raises(glint.InputError, match=r"expected rel=NUMBER, abs=NUMBER or scene"):
        glint.localize(scene, measured, method="ml", noise="shot")


def test_readings_that_are_not_positive_finite_are_left_out_with_a_warning():
    # As glint localize leaves such rows out (and names them): the estimate of the rest.
    scene = glint.Scene.load(MOUSE4)
    power = scene.simulate().power
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        clean = glint.localize(scene, power, method="ml")
    bad = power.copy()
    bad[0, 1, 2], bad[0, 2, 3], bad[0, 3, 3] = -1e-3, np.inf, 0.0
    with pytest.warns(RuntimeWarning, match=r"^power: 3 readings are not a positive finite number and left out, .*"
                                            r"\(the first: power\[0, 1, 2\] = -0.001\)"):
        e = glint.localize(scene, bad, method="ml")
    assert e.status[0] == "ok"
    assert np.allclose(e.position, clean.position, atol=1e-9)
    missing = bad.copy()
    missing[0, 1, 2], missing[0, 2, 3], missing[0, 3, 3] = np.nan, np.nan, np.nan
    assert np.array_equal(glint.localize(scene, missing, method="ml").position, e.position)


def test_the_goodness_of_fit_of_ml_is_the_chi_square_of_its_residual():
    # Ideal readings with Gaussian noise of their standard errors: fit_p is P(chi^2_12 >= 16 r^2)
    # (16 readings, 4 unknowns) and not small; ray-traced Lambert readings under the sum model:
    # fit_p ~ 0 and a RuntimeWarning, as glint localize warns.
    scene = glint.Scene.load(MOUSE4)
    clean = scene.simulate().power
    rng = np.random.default_rng(7)
    se = 1e-3 * clean
    noisy = clean + se * rng.standard_normal(clean.shape)
    e = glint.localize(scene, noisy, se, method=["ml", "selig"])
    ml = e["ml"]
    chi2 = 16 * ml.residual[0] ** 2
    # Q(6, chi2 / 2) in closed form: exp(-y) * sum_{k<6} y^k / k!
    y = chi2 / 2
    q = np.exp(-y) * sum(y ** k / math.factorial(k) for k in range(6))
    assert ml.fit_p[0] == pytest.approx(q, rel=1e-10)
    assert np.isnan(e["selig"].fit_p[0])
    assert np.isnan(glint.localize(scene, clean, method="ml").fit_p[0])  # no stderr: the 1 % default
    lam = glint.Scene.load(MOUSE4.replace("mouse4.toml", "mouse4-lambert.toml"),
                           overrides={"simulation.model": "raytrace", "simulation.samples": 2000})
    sim = lam.simulate()
    with pytest.warns(RuntimeWarning, match=r"ml: 1 of its 1 estimates fit their readings worse than the standard errors allow"):
        far = glint.localize(lam, sim.power, sim.stderr, method="ml")
    assert far.fit_p[0] < 1e-3


def test_an_object_cutting_the_sensor_plane_is_the_input_error_of_the_cli():
    low = ["positions.list=[[5.0,4.0,3.0],[5.0,4.0,0.3]]"]
    r = cli("check", MOUSE4, "--set", low[0])
    assert r.returncode == 2
    with pytest.raises(glint.InputError) as e:
        glint.Scene.load(MOUSE4, low)
    assert str(e.value) in r.stderr
    assert "cuts the sensor plane at sweep position 1" in str(e.value)
    s = glint.Scene.load(MOUSE4, low, allow_overlap=True)
    assert any("cuts the sensor plane at sweep position 1" in w for w in s.check())
    r = cli("check", MOUSE4, "--set", low[0], "--allow-overlap")
    assert r.returncode == 0 and "warning:" in r.stderr and "cuts the sensor plane" in r.stderr


def test_python_runs_while_a_trace_runs():
    scene = glint.Scene.load(HAND, overrides={"simulation.samples": 40000})
    done = {}

    def trace():
        done["start"] = time.perf_counter()
        done["sim"] = scene.simulate(model="raytrace", threads=1)
        done["end"] = time.perf_counter()

    t = threading.Thread(target=trace)
    t.start()
    stamps = []
    ticks = 0
    while t.is_alive():
        ticks += 1
        if ticks % 1000 == 0:
            stamps.append(time.perf_counter())
    t.join()
    assert "sim" in done and done["sim"].power.shape[0] == 5
    start, end = done["start"], done["end"]
    assert end - start > 0.2, "the trace was too short to tell"
    # Python ran in the middle of the trace (with the GIL held there would be no stamps there).
    inside = [s for s in stamps if start + 0.1 < s < end - 0.05]
    print(f"{len(inside) * 1000} iterations of Python inside {end - start:.2f} s of tracing")
    assert len(inside) > 10


def test_help_and_docstrings():
    assert glint.__doc__ and "numpy" in glint.__doc__
    assert "docs/errors.md" in glint.InputError.__doc__
    for name in glint.__all__:
        obj = getattr(glint, name)
        if callable(obj) and name != "InputError":
            assert obj.__doc__, name
    for cls in [glint.Scene, glint.Simulation, glint.GapResult, glint.CalibratedModel, glint.Estimates]:
        assert cls.__doc__, cls
        for n, v in vars(cls).items():
            if not n.startswith("_"):
                assert getattr(v, "__doc__", None), f"{cls.__name__}.{n}"
    import pydoc
    assert "localize" in pydoc.render_doc(glint)


def test_three_colocated_sensors_are_unidentifiable_until_the_gain_is_known():
    text = Path(MOUSE4).read_text().replace('[[sensors]]\nname = "F4"\nposition = [2.0, 9.0, 0.0]\n\n', "")
    scene = glint.Scene.from_toml(text, path="tri.toml", overrides={"simulation.samples": 500})
    sim = scene.simulate()
    unknown = glint.localize(scene, sim.power, method="ml")
    assert list(unknown["status"]) == ["unidentifiable"]
    known = glint.localize(scene, sim.power, method="ml", gain=1.0)
    assert list(known["status"]) == ["ok"]
    assert np.linalg.norm(known["position"][0] - np.array([0.05, 0.04, 0.03])) < 1e-9
    r = glint.gap(scene, methods="ml", models=["sum"], gain="known")
    ideal = [e for e in r.summary["entries"] if e["input"] == "ideal"][0]
    assert r.summary["gain"] == "known" and ideal["ok_fraction"] == 1.0 and ideal["error_m"]["max"] < 1e-9
    model = glint.calibrate(scene, samples=500, gain="known")
    assert model.json().count('"gain": "known"') == 1
    # gain= takes what --gain takes: "known" is the scene's simulation.gain (1 against a model),
    # "unknown" is estimated even against a model calibrated with the gain known.
    assert list(glint.localize(scene, sim.power, method="ml", gain="known")["status"]) == ["ok"]
    assert list(glint.localize(scene, sim.power, method="ml", gain="unknown")["status"]) == ["unidentifiable"]
    assert list(glint.localize(scene, sim.power, model=model, gain="unknown").status) == ["unidentifiable"]
    assert list(glint.localize(scene, sim.power, model=model).status) == ["ok"]  # the model's default, unchanged
    assert list(glint.localize(scene, sim.power, model=model, gain="known").status) == ["ok"]
    for bad in (True, "kn", -1.0, float("nan"), [1.0]):
        with pytest.raises(glint.InputError, match="gain"):
            glint.localize(scene, sim.power, method="ml", gain=bad)
    with pytest.raises(glint.InputError, match="gain: expected unknown or known"):
        glint.calibrate(scene, gain=1.0)


def test_separate_emitters_and_receivers():
    # 1 LED + 4 photodiodes: the scene's elements in file order, only the measured pairs traced.
    scene = glint.Scene.load(str(Path(MOUSE4).parent / "1led-4pd.toml"))
    parts = [s["part"] for s in scene.sensors]
    assert parts == ["emitter", "receiver", "receiver", "receiver", "receiver"]
    assert scene.sensors[0]["receiver"] is None and scene.sensors[1]["emitter"] is None
    sim = scene.simulate()
    power = sim.power[0]
    assert np.all(np.isfinite(power[0, 1:])) and np.all(power[0, 1:] > 0)
    assert np.all(np.isnan(power[1:, :])) and np.isnan(power[0, 0])
    p = np.array([0.005, 0.008, 0.03])
    # 000 eq. 1 written out: g / (|p - e| + |p - r|)^2, g = 1.
    led = np.array(scene.sensors[0]["emitter"]["position_m"])
    for r in range(1, 5):
        pd = np.array(scene.sensors[r]["receiver"]["position_m"])
        s = np.linalg.norm(p - led) + np.linalg.norm(p - pd)
        assert abs(power[0, r] - 1.0 / s**2) < 1e-12 * power[0, r]
    for gain in (None, 1.0):
        est = glint.localize(scene, sim.power, method="ml", gain=gain)
        assert list(est["status"]) == ["ok"]
        assert np.linalg.norm(est["position"][0] - p) < 1e-9
    assert list(glint.localize(scene, sim.power, method="spheroid")["status"]) == ["unsupported"]


def test_two_plane_patterns_are_exposed():
    text = Path(MOUSE4).read_text().replace(
        "[receiver]\narea = 0.01\nexponent = 1.0\n",
        "[receiver]\narea = 0.01\npattern = [[0.0, 1.0], [45.0, 0.5], [90.0, 0.0]]\n"
        "pattern_90 = [[0.0, 1.0], [30.0, 0.5], [80.0, 0.0]]\n")
    scene = glint.Scene.from_toml(text, path="two-planes.toml")
    rec = scene.sensors[0]["receiver"]
    assert rec["pattern"][1] == (45.0, 0.5) and rec["pattern_90"][1] == (30.0, 0.5)
    assert scene.sensors[0]["emitter"]["pattern_90"] is None


def test_measured_and_mixture_materials_are_described():
    m = glint.Scene.load(str(SRC / "scenes" / "mouse4-measured.toml")).object["material"]
    assert m["model"] == "measured" and m["format"] == "csv" and m["file"] == "brdf/phong-k10.csv"
    assert m["reflectance"] == pytest.approx(0.6, abs=0.01) and m["albedo_max"] >= m["reflectance"]
    mix = glint.Scene.load(MOUSE4, overrides={
        "material.model": "mixture",
        "material.components": [{"model": "lambert", "reflectance": 0.5, "weight": 0.8},
                                {"model": "phong", "reflectance": 0.6, "exponent": 30.0, "weight": 0.2}]})
    c = mix.object["material"]["components"]
    assert [x["model"] for x in c] == ["lambert", "phong"] and c[1]["exponent"] == 30.0 and c[0]["weight"] == 0.8
    assert mix.object["material"]["reflectance"] == pytest.approx(0.52)


def test_several_objects_are_described_and_traced():
    path = str(SRC / "scenes" / "ball-and-bezel.toml")
    scene = glint.Scene.load(path)
    assert scene.object["shape"] == "sphere" and scene.object["index"] == 0
    assert scene.object["material"]["name"] == "matt"
    (bezel,) = scene.fixed_objects
    assert bezel["index"] == 1 and bezel["shape"] == "mesh" and bezel["material"]["model"] == "phong"
    assert bezel["position_m"] == pytest.approx((0.105, 0.0, 0.0))
    near = scene.simulate(samples=4000).power
    away = glint.Scene.load(path, overrides={"objects[1].position": [200.0, 0.0, 0.0]}).simulate(samples=4000).power
    assert np.all(np.isfinite(near)) and (near > 1.05 * away).sum() >= 4
    with pytest.raises(glint.InputError, match=r"objects\[0\]: the tracked object cuts the fixed objects\[1\]"):
        glint.Scene.load(path, overrides={"objects[0].position": [11.0, 4.0, 0.6]})


def test_the_bidirectional_estimator_from_python():
    # simulation.estimator as an override: the bidirectional powers agree with the emitter
    # side's within their errors, and a scene it cannot trace (a mirror) is an InputError
    # naming the key.
    emitter = glint.Scene.load(LAMBERT).simulate(model="raytrace", samples=4000, threads=1)
    scene = glint.Scene.load(LAMBERT, overrides={"simulation.estimator": "bidirectional"})
    assert scene.simulation["estimator"] == "bidirectional"
    both = scene.simulate(model="raytrace", samples=4000, threads=1)
    assert np.all(np.isfinite(both.power)) and np.all(both.stderr > 0)
    assert np.all(np.abs(both.power - emitter.power) < 4.5 * np.hypot(both.stderr, emitter.stderr))
    assert both.energy_budget["relative_closure"] < 1e-9
    with pytest.raises(glint.InputError, match="simulation.estimator: bidirectional needs reciprocal diffuse"):
        glint.Scene.load(MOUSE4, overrides={"simulation.estimator": "bidirectional"})


def test_results_say_what_they_hold(tmp_path):
    scene = glint.Scene.load(MOUSE4, overrides={"simulation.samples": 300})
    assert repr(scene.simulate()) == "glint.Simulation('ideal-sum', 1 positions, 4 sensors, 300 samples)"
    model = glint.calibrate(scene, samples=300)
    model.save(tmp_path / "m.json")
    loaded = glint.CalibratedModel.load(tmp_path / "m.json")
    assert loaded.usable_pairs == model.usable_pairs == 16  # counted from the file when loaded
    assert repr(loaded) == repr(model) == "glint.CalibratedModel('table', 4 sensors, 16 usable pairs)"
    assert repr(glint.gap(scene, methods="ml", models=["sum"])).startswith("glint.GapResult(120 positions, inputs ['ideal', 'raytrace']")


def test_a_missed_target_rel_error_warns_and_is_the_meta_json_of_glint_simulate(tmp_path):
    run_ok("simulate", LAMBERT, "--target-rel-error", "0.001", "--out", tmp_path, "--quiet")
    meta = json.loads((tmp_path / "meta.json").read_text())
    scene = glint.Scene.load(LAMBERT)
    with pytest.warns(RuntimeWarning, match=r"rows are above --target-rel-error 0.001"):
        sim = scene.simulate(target_rel_error=0.001)
    assert sim.target_rel_error_missed == meta["target_rel_error_missed"] and sim.target_rel_error_missed["rows"] > 0
    rel = sim.stderr / sim.power
    assert int((rel > 0.001).sum()) == sim.target_rel_error_missed["rows"]
    assert scene.simulate().target_rel_error_missed is None
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(glint.InputError, match=r"target_rel_error must be a finite number >= 0 \(got (-1|nan|inf)\)"):
            scene.simulate(target_rel_error=bad)


def test_sensors_on_a_ceiling_locate_the_object_below_them():
    # The sensors face down (-z) and the ball is 3 cm below them: every localiser answers
    # below, on the side the sensors face (it answered the mirror image above).
    down = {f"sensors[{i}].normal": [0.0, 0.0, -1.0] for i in range(4)}
    down |= {"object.position": [5.0, 4.0, -3.0], "gap": {"list": [[5.0, 4.0, -3.0]]},
             "calibration": {"grid": {"min": [3.0, 3.0, -6.0], "max": [8.0, 9.0, -2.0], "steps": [2, 2, 2]}}}
    scene = glint.Scene.load(MOUSE4, overrides=down)
    sim = scene.simulate()
    for name, est in glint.localize(scene, sim.power, method="all").items():
        assert est.status[0] == "ok", name
        np.testing.assert_allclose(est.position[0], [0.05, 0.04, -0.03], atol=1e-9, err_msg=name)


def test_ctrl_c_stops_a_long_simulation():
    # The sweeps check for signals between blocks of positions (the GIL is released while
    # they trace): Ctrl-C raises KeyboardInterrupt in the caller instead of tracing on.
    import signal
    import sys
    import textwrap
    child = textwrap.dedent(f"""
        import signal, sys
        signal.signal(signal.SIGINT, signal.default_int_handler)
        import glint
        scene = glint.Scene.load({HAND!r}, overrides={{"simulation.model": "raytrace", "simulation.samples": 20000,
            "positions": {{"grid": {{"min": [5.5, 6.0, 7.0], "max": [5.5, 6.0, 15.0], "steps": [1, 1, 1000]}}}}}})
        print("tracing", flush=True)
        try:
            scene.simulate(threads=1)
            print("finished", flush=True)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
        """)
    p = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "tracing"
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=600)  # a run that is not stopped ends in "finished", or is killed here
        assert out.strip() == "interrupted" and p.returncode == 0
    finally:
        p.kill()
