"""glint: a physically based simulator of active infrared position sensors, from Python.

The same library as the ``glint`` command line, numpy in and numpy out:

    >>> import glint
    >>> scene = glint.Scene.load("scenes/hand-left.toml", overrides={"simulation.samples": 5000})
    >>> sim = scene.simulate()                      # ray-traced: the scene's simulation.model
    >>> sim.power.shape                             # (positions, emitters, receivers), W
    (5, 4, 4)
    >>> est = glint.localize(scene, sim.power, sim.stderr, method="ml")
    >>> est.position                                # (positions, 3), metres
    >>> est.status                                  # "ok", "inadmissible", ...

Conventions:
  * lengths are metres in every array (scene files choose their own unit, see Scene.units);
  * powers are (P, N, N) float64 arrays indexed [position, emitter, receiver], in W times the
    receiver's responsivity, exactly the numbers of ``glint simulate``'s measurements.csv;
  * bad input raises glint.InputError (a ValueError) with the message and the file:line:column
    location the command line prints;
  * every long computation releases the GIL: other Python threads run while glint traces.

Documentation: docs/python.md (a custom study in Python), docs/scene-format.md, docs/gap.md.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import warnings
from typing import Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import CalibratedModel, GapResult, InputError, Simulation, read_png

__version__ = _core.__version__
__all__ = [
    "Scene", "Simulation", "Estimates", "GapResult", "CalibratedModel", "InputError",
    "localize", "gap", "calibrate", "crlb", "layout_analyze", "render", "read_png", "__version__",
]


def _toml_value(value) -> str:
    """A Python value as a TOML value (the VALUE of --set KEY=VALUE)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            raise InputError(f"overrides: {value!r} is not a finite number")
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string: JSON's escapes are TOML's
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(v) for v in list(value)) + "]"
    raise InputError(f"overrides: cannot write {value!r} ({type(value).__name__}) as a TOML value")


def _overrides(overrides) -> list:
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [f"{k}={_toml_value(v)}" for k, v in overrides.items()]
    return [str(o) for o in overrides]  # already "KEY=VALUE" strings, as for --set


class Scene:
    """A scene file, parsed and validated (docs/scene-format.md).

    Make one with Scene.load(path) or Scene.from_toml(text). Its arrays are in metres.
    """

    def __init__(self, core):
        self._core = core

    @staticmethod
    def load(path: Union[str, os.PathLike], overrides: Union[Mapping, Sequence[str], None] = None,
             allow_overlap: bool = False) -> "Scene":
        """Parses the scene file at `path` with `overrides` applied before validation.

        overrides: {"object.radius": 0.3, "object.position": [7.0, 8.0, 4.0]} (Python values,
        written as TOML) or ["object.radius=0.3", ...] (the strings of --set KEY=VALUE).
        Raises glint.InputError naming the file, line, column and key, and when the object
        cuts the sensor plane at a sweep position unless allow_overlap (then it is one of
        the scene's warnings, check()), as the command line's --allow-overlap.
        """
        return Scene(_core.Scene._load(os.fspath(path), _overrides(overrides), allow_overlap))

    @staticmethod
    def from_toml(text: str, path: str = "<string>", overrides=None, allow_overlap: bool = False) -> "Scene":
        """Parses scene text; `path` names it in messages and anchors relative mesh paths."""
        return Scene(_core.Scene._from_toml(text, path, _overrides(overrides), allow_overlap))

    path = property(lambda self: self._core.path, doc="The scene file as given.")
    units = property(lambda self: self._core.units, doc="The scene file's length unit (arrays are in metres).")
    overrides = property(lambda self: self._core.overrides, doc="The overrides applied, as KEY=VALUE strings.")
    sensors = property(lambda self: self._core.sensors, doc="The sensors: name, position_m, normal, emitter, receiver.")
    sensor_names = property(lambda self: self._core.sensor_names, doc="The sensors' names, in order.")
    object = property(lambda self: self._core.object,
                      doc="The tracked object: shape, radius_m, mesh, position_m, material..., index (in [[objects]]).")
    fixed_objects = property(lambda self: self._core.fixed_objects,
                             doc="The fixed objects of [[objects]], each a dict as `object` (with its index), in file order.")
    positions = property(lambda self: self._core.positions, doc="The sweep ([positions]), (P, 3) metres.")
    gap_positions = property(lambda self: self._core.gap_positions, doc="The gap study's sweep, (P, 3) metres.")
    calibration_positions = property(lambda self: self._core.calibration_positions, doc="The calibration sweep, (P, 3) metres.")
    simulation = property(lambda self: self._core.simulation, doc="[simulation]: model, gain, samples, max_bounces, seed.")
    has_noise = property(lambda self: self._core.has_noise, doc="True when the scene has [noise] (Simulation.measured).")

    def check(self) -> list:
        """Builds the object (loads the mesh) and returns every warning, as `glint check` prints them."""
        return self._core.check()

    def simulate(self, model: Optional[str] = None, samples: Optional[int] = None, target_rel_error: float = 0.0,
                 threads: int = 0) -> Simulation:
        """The power of every (emitter, receiver) pair at every sweep position.

        model: "ideal-sum" (000 eq. 1), "ideal-product" (eq. 2) or "raytrace" (default: the
        scene's simulation.model). samples: Monte Carlo samples per emitter and position
        (default: simulation.samples). target_rel_error > 0 adds batches until every receiver's
        relative standard error is at most this (a RuntimeWarning, and .target_rel_error_missed,
        say which rows the samples left above it). threads: 0 uses every core; the result does
        not depend on it. The same numbers as `glint simulate` (Simulation.to_csv writes its bytes).
        """
        sim = self._core._simulate(model, samples, float(target_rel_error), _threads(threads))
        if sim._target_warning:
            warnings.warn(sim._target_warning, RuntimeWarning, stacklevel=2)
        return sim

    def __repr__(self):
        return f"glint.Scene({self.path!r}, {len(self.sensor_names)} sensors, {len(self.positions)} positions)"


class Estimates:
    """One localiser's estimates over positions: position (P, 3) metres (NaN where not ok),
    status (P,) strings, residual (P,), scale (P,) (the estimated gain), and notes: {position
    index: why} for every position that is not ok (estimates.csv has the status only), and
    in_plane (P,) bool: the ok estimates in the array's plane (within 1e-6 of its size), where
    no object above the sensors can be (a RuntimeWarning counts them, as glint localize does),
    and on_box_face (P,) bool: against a calibrated model, the ok estimates on a face of its
    box, where the localiser holds them because the model does not extrapolate (their readings
    may come from outside the calibration sweep; a RuntimeWarning counts them too), and fit_p
    (P,): for ml and calibrated, the goodness of fit, P(chi^2 >= the estimate's sum of squared
    normalised residuals) over the readings less the unknowns (NaN where not ok, for the other
    methods, for an exactly determined fit, or when a sigma was the 1 % default: no stderr
    and no noise); a RuntimeWarning counts the fits below 0.001, as glint localize does."""

    def __init__(self, d):
        self.method = d["method"]
        self.position = d["position"]
        self.status = d["status"]
        self.residual = d["residual"]
        self.scale = d["scale"]
        self.notes = d["notes"]
        self.in_plane = d["in_plane"]
        self.on_box_face = d["on_box_face"]
        self.fit_p = d["fit_p"]

    @property
    def ok(self) -> np.ndarray:
        """(P,) bool: the positions where the method gave an estimate."""
        return self.status == "ok"

    # The same arrays by other names: est["position"], est.positions, and unpacking
    # `position, status, residual = glint.localize(...)`.
    _aliases = {"position": "position", "positions": "position", "estimates": "position", "status": "status",
                "statuses": "status", "residual": "residual", "residuals": "residual", "scale": "scale", "gain": "scale",
                "ok": "ok", "method": "method"}

    def __getitem__(self, key):
        """est["position"], est["status"], est["residual"], est["scale"] (and their plurals)."""
        try:
            return getattr(self, self._aliases[key])
        except KeyError:
            raise KeyError(f"{key!r} (the fields are position, status, residual, scale, ok)") from None

    def keys(self):
        """The fields: position, status, residual, scale."""
        return ["position", "status", "residual", "scale"]

    def __iter__(self):
        """Unpacks as (position, status, residual)."""
        return iter((self.position, self.status, self.residual))

    positions = property(lambda self: self.position, doc="The same as position.")
    statuses = property(lambda self: self.status, doc="The same as status.")
    residuals = property(lambda self: self.residual, doc="The same as residual.")

    def __repr__(self):
        return f"glint.Estimates({self.method!r}, {int(self.ok.sum())} of {len(self.status)} ok)"


def _threads(threads) -> int:
    if isinstance(threads, bool) or not isinstance(threads, numbers.Integral) or threads < 0:
        raise InputError(f"threads: must be 0 (every core) or a thread count (got {threads!r})")
    return int(threads)


def _gain_text(gain, values: bool = True) -> Optional[str]:
    """gain as the command line's --gain takes it: "unknown", "known" or (values) a number."""
    if gain is None:
        return None
    if isinstance(gain, str):
        return gain
    if values and isinstance(gain, numbers.Real) and not isinstance(gain, bool):
        return repr(float(gain))
    expected = "unknown, known or a positive number" if values else "unknown or known"
    raise InputError(f"gain: expected {expected} (got {gain!r})")


def localize(scene: Scene, power, stderr=None, method: Union[str, Sequence[str]] = "ml",
             gain: Union[str, float, None] = None,
             model: Union[str, CalibratedModel, os.PathLike, None] = None, noise: Optional[str] = None,
             threads: int = 0):
    """The localisers of the papers on readings, vectorised over positions (docs/localizers.md).

    power, stderr: (P, N, N) arrays [position, emitter, receiver] (or (N, N) for one position);
    NaN marks a missing reading, and in stderr an unknown error (else finite and >= 0, or an
    InputError). method: a name (spheroid, sphere, hanebeck, trilateration,
    selig, ml) giving one Estimates, or a list of names / "all" giving {name: Estimates}.
    gain: as `glint localize --gain`: "unknown" (estimated with the position), "known" (the
    scene's simulation.gain; 1 against a calibrated model) or the gain's value; None (default):
    unknown, or known for a model calibrated with the gain known. model: "sum" (000 eq. 1, default), "product"
    (eq. 2), or a CalibratedModel (or its file): maximum likelihood against it.
    noise: "rel=X" or "abs=X" for the weights (default: stderr), or "scene": each reading's
    standard error from the scene's [noise] model at the reading, in quadrature with stderr
    (`glint localize --noise scene`). The numbers of `glint localize`.
    """
    methods = [method] if isinstance(method, str) and method != "all" else (["all"] if method == "all" else list(method))
    cal = None
    if isinstance(model, CalibratedModel):
        cal, model = model, "sum"
    elif model is not None and model not in ("sum", "product"):
        path = os.fspath(model)
        if not os.path.exists(path):
            raise InputError(f"model {path}: expected sum, product or a calibrated model file (no such file)")
        cal, model = CalibratedModel.load(path), "sum"
    out, notices = _core._localize(scene._core, np.asarray(power, dtype=np.float64),
                                    None if stderr is None else np.asarray(stderr, dtype=np.float64), methods,
                                    _gain_text(gain), model or "sum", cal, noise, _threads(threads))
    for w in notices:
        warnings.warn(w, RuntimeWarning, stacklevel=2)
    results = {d["method"]: Estimates(d) for d in out}
    if isinstance(method, str) and method != "all":
        return next(iter(results.values()))
    return results


def gap(scene: Scene, methods: Union[str, Sequence[str]] = "all", models: Sequence[str] = ("sum", "product"),
        calibrated: Union[CalibratedModel, os.PathLike, str, None] = None, gain: Union[str, float] = "unknown",
        threads: int = 0) -> GapResult:
    """The gap study of the scene's [gap] sweep (docs/gap.md): every localiser under each
    assumed model on the ideal, the ray-traced and (with [noise]) the noisy readings.

    gain: "unknown" (default), "known" or a value: what the localisers are told (`glint gap
    --gain`). Returns a GapResult: .array (gap.npy), .positions, .inputs, .models, .methods, .fields,
    .power / .stderr (the ray-traced readings), .summary (summary.json as a dict),
    .summary_markdown(), .write(dir) (the five files of `glint gap`).
    """
    names = [methods] if isinstance(methods, str) else list(methods)
    cal_file = ""
    if calibrated is not None and not isinstance(calibrated, CalibratedModel):
        cal_file = os.fspath(calibrated)
        calibrated = CalibratedModel.load(cal_file)
    r = _core._gap(scene._core, names, list(models), calibrated, cal_file, _gain_text(gain) or "unknown",
                   _threads(threads))
    for w in r._warnings:
        warnings.warn("gap: " + w, RuntimeWarning, stacklevel=2)
    return r


GapResult.summary = property(lambda self: json.loads(self._summary_json()),
                             doc="summary.json of the study, as a dict (the numbers `glint gap` writes).")


def _gap_getitem(self, key):
    """r["entries"], r["range_sum_exponent"], ...: the keys of summary.json."""
    return self.summary[key]


def _gap_iter(self):
    """Unpacks as (array, summary): gap.npy's array and summary.json's dict."""
    return iter((self.array, self.summary))


GapResult.__getitem__ = _gap_getitem
GapResult.__iter__ = _gap_iter
GapResult.__repr__ = lambda self: (f"glint.GapResult({len(self.positions)} positions, inputs {self.inputs}, "
                                   f"models {self.models}, {len(self.methods)} methods)")
Simulation.target_rel_error_missed = property(
    lambda self: None if self._target_rel_error_missed_json is None else json.loads(self._target_rel_error_missed_json),
    doc="With target_rel_error: the rows the samples left above it ({'rows', 'worst'}: meta.json's "
        "target_rel_error_missed); None without a target.")
Simulation.__repr__ = lambda self: (f"glint.Simulation({self.model!r}, {len(self.positions)} positions, "
                                    f"{self.power.shape[1]} sensors, {self.samples} samples)")
CalibratedModel.__repr__ = lambda self: (f"glint.CalibratedModel({self.form!r}, {len(self.sensor_names)} sensors, "
                                         f"{self.usable_pairs} usable pairs)")


def calibrate(scene: Scene, form: str = "table", samples: Optional[int] = None, gain: str = "unknown",
              threads: int = 0) -> CalibratedModel:
    """Traces the scene's calibration sweep and fits the calibrated forward model (docs/gap.md).

    form: "table" (needs a grid sweep) or "parametric". samples: per emitter (default:
    calibration.samples, else simulation.samples). gain: "unknown" or "known" (`glint calibrate
    --gain`, recorded in the model). The model of `glint calibrate`: .save(path)
    writes its bytes; pass it to localize(model=...) or gap(calibrated=...).
    """
    return _core._calibrate(scene._core, form, samples, _gain_text(gain, values=False) or "unknown", _threads(threads))


def crlb(scene: Scene, positions=None, noise: str = "rel=0.01", gain: Optional[str] = None,
         model: Union[str, "CalibratedModel", os.PathLike] = "sum") -> dict:
    """The Cramer-Rao bound of the position (docs/localizers.md) at `positions` ((P, 3) finite metres;
    default: the sweep) for Gaussian noise on the powers ("rel=X", "abs=X", or "scene": the
    scene's [noise] reading model at each mean power), the gain "unknown" or "known" (None:
    unknown, or known for a model calibrated with the gain known), under model "sum" or
    "product" (the scene's simulation.gain times eq. 1 or 2) or a CalibratedModel (or its
    file): the bound against its powers, inside its box only. `glint crlb`'s numbers.

    Returns {"positions", "cov" (P, 3, 3) m^2, "sqrt_trace" (P,) m, "gdop" (P,), "ok" (P,),
    "note" (P,) str}: crlb.csv's columns. cov and sqrt_trace are NaN where ok is False; gdop
    depends on the geometry alone and is NaN only where the range sums do not fix the
    position or the position is on or below a planar array's plane (where no object can be);
    note says why either is missing ("" when neither is).
    """
    if gain not in (None, "unknown", "known"):
        raise InputError(f"gain: expected unknown or known (got {gain!r})")
    cal = None
    if isinstance(model, CalibratedModel):
        cal, model = model, "sum"
    elif model not in ("sum", "product"):
        path = os.fspath(model)
        if not os.path.exists(path):
            raise InputError(f"model {path}: expected sum, product or a calibrated model file (no such file)")
        cal, model = CalibratedModel.load(path), "sum"
    pos = None if positions is None else np.asarray(positions, dtype=np.float64)
    r = _core._crlb(scene._core, pos, noise, None if gain is None else gain == "unknown", model, cal)
    w = r.pop("_warning")
    if w:
        warnings.warn("crlb: " + w, RuntimeWarning, stacklevel=2)
    return r


def layout_analyze(scene: Scene, out: Union[str, os.PathLike, None] = None) -> dict:
    """The layout analysis of `glint layout analyze` (docs/layout.md): circumcentres, their
    coincidence, curve angles, CRLB, GDOP and 004's measures over the study volume; with `out`
    also its four files. Returns a dict with "measures" (P, 6) and its "fields"."""
    return _core._layout_analyze(scene._core, None if out is None else os.fspath(out))


def render(scene: Scene, width: int = 1600, height: int = 1200, camera: Union[str, Mapping, None] = None,
           show: Iterable[str] = (), position: int = 0, supersample: int = 3, background: str = "white",
           lobes: bool = True, labels: bool = True, pair: Optional[str] = None, rays: int = 24,
           threads: int = 0) -> np.ndarray:
    """An off-screen snapshot of the scene (docs/pictures.md) as an (H, W, 3) uint8 array: the
    pixels `glint render` writes to its PNG with the same options.

    camera: "eye=x,y,z target=x,y,z up=x,y,z fov=deg" or {"eye": (x, y, z), "fov": 30, ...} in the
    scene's unit (keys not given keep the default view's). show: any of rays, spheroid, curves,
    estimates, all. pair: "EMITTER,RECEIVER" for the spheroid.
    """
    if isinstance(camera, Mapping):
        camera = " ".join(f"{k}={','.join(repr(float(x)) for x in v) if isinstance(v, (list, tuple, np.ndarray)) else v}"
                          for k, v in camera.items())
    cam = [] if camera is None else [camera]
    return _core._render(scene._core, int(width), int(height), cam, list(show), int(position), int(supersample), background,
                         bool(lobes), bool(labels), pair, int(rays), _threads(threads))
