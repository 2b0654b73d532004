// glint._core: the pybind11 bindings of glint::studies (python/glint/__init__.py is the
// documented front). numpy in, numpy out; every long computation runs with the GIL released.
// Layouts: positions (P, 3) float64 in metres; powers (P, N, N) float64 in W, [position,
// emitter, receiver]; glint's InputError becomes glint.InputError with the same message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <filesystem>

#include <memory>
#include <optional>
#include <sstream>

#include "glint/localizer/calibrated.h"
#include "glint/optics/error.h"
#include "glint/render/image.h"
#include "glint/render/snapshot.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_parser.h"
#include "glint/studies/array.h"
#include "glint/studies/calibrate.h"
#include "glint/studies/files.h"
#include "glint/studies/gap.h"
#include "glint/studies/layout.h"
#include "glint/studies/localize.h"
#include "glint/studies/pictures.h"
#include "glint/studies/simulate.h"

namespace py = pybind11;
using namespace glint;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

Array vectors(const std::vector<Vec3>& v) {
  Array a({py::ssize_t(v.size()), py::ssize_t(3)});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) m(py::ssize_t(i), k) = v[i][k];
  return a;
}

Array vec3(const Vec3& v) {
  Array a(3);
  for (int k = 0; k < 3; ++k) a.mutable_at(k) = v[k];
  return a;
}

// (positions x n^2) -> (P, n, n)
Array cube(const Eigen::MatrixXd& m, std::size_t n) {
  Array a({py::ssize_t(m.rows()), py::ssize_t(n), py::ssize_t(n)});
  auto o = a.mutable_unchecked<3>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (std::size_t k = 0; k < n * n; ++k) o(i, py::ssize_t(k / n), py::ssize_t(k % n)) = m(i, Eigen::Index(k));
  return a;
}

// (P, n, n), (n, n) or (P, n^2) -> (positions x n^2)
Eigen::MatrixXd flat(const Array& a, std::size_t n, const char* name) {
  const auto info = a.request();
  const py::ssize_t nn = py::ssize_t(n * n);
  py::ssize_t rows = 0;
  if (info.ndim == 3 && info.shape[1] == py::ssize_t(n) && info.shape[2] == py::ssize_t(n)) rows = info.shape[0];
  else if (info.ndim == 2 && info.shape[0] == py::ssize_t(n) && info.shape[1] == py::ssize_t(n)) rows = 1;
  else if (info.ndim == 2 && info.shape[1] == nn) rows = info.shape[0];
  else
    throw InputError(std::string(name) + ": expected shape (positions, " + std::to_string(n) + ", " + std::to_string(n) + ") for the scene's " +
                     std::to_string(n) + " sensors");
  Eigen::MatrixXd m(rows, nn);
  const double* p = static_cast<const double*>(info.ptr);
  for (py::ssize_t i = 0; i < rows; ++i)
    for (py::ssize_t k = 0; k < nn; ++k) m(i, k) = p[i * nn + k];
  return m;
}

// The readings of power that are neither NaN (missing) nor a positive finite number: left out
// by the localisers, as the measurement reader leaves them out. Empty when there are none.
std::string leftOutReadings(const Eigen::MatrixXd& power, std::size_t n) {
  std::size_t count = 0;
  Eigen::Index fi = 0, fk = 0;
  for (Eigen::Index i = 0; i < power.rows(); ++i)
    for (Eigen::Index k = 0; k < power.cols(); ++k)
      if (const double v = power(i, k); !std::isnan(v) && !(std::isfinite(v) && v > 0))
        if (count++ == 0) fi = i, fk = k;
  if (count == 0) return "";
  std::ostringstream msg;
  msg.precision(15);
  msg << "power: " << count << (count == 1 ? " reading is" : " readings are")
      << " not a positive finite number and left out, as glint localize leaves them out (the first: power[" << fi << ", "
      << fk / Eigen::Index(n) << ", " << fk % Eigen::Index(n) << "] = " << power(fi, fk) << ")";
  return msg.str();
}

// The stderr argument of localize: the shape of power; NaN is an unknown error (the empty
// stderr field of a measurement file), anything else a finite non-negative number, as the
// measurement reader requires.
Eigen::MatrixXd standardErrors(const Array& a, std::size_t n) {
  Eigen::MatrixXd m = flat(a, n, "stderr");
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index k = 0; k < m.cols(); ++k) {
      const double v = m(i, k);
      if (std::isnan(v) || (v >= 0 && std::isfinite(v))) continue;
      std::ostringstream msg;
      msg << "stderr[" << i << ", " << k / Eigen::Index(n) << ", " << k % Eigen::Index(n)
          << "]: expected a non-negative standard error, or NaN for an unknown one (got " << v << ")";
      throw InputError(msg.str());
    }
  return m;
}

// One output file, as the command line writes its --out FILE: its folders made, the file
// locked against another writer, written to a temporary, synced and renamed into place.
void writeOutputFile(const std::filesystem::path& path, std::string_view bytes) {
  const studies::OutputFolder out(path.string(), "path", true, studies::OutputFolder::Kind::File);
  studies::writeFileAtomically(path.string(), bytes);
}

// Ctrl-C in Python: the sweeps report progress between blocks, on the thread that called
// them (studies/sweep.h), with the GIL released; a KeyboardInterrupt (or whatever the signal
// handler raised) stops the sweep there and reaches the caller.
studies::ProgressFn interruptible() {
  return [](std::size_t, std::size_t) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  };
}

py::dict budgetDict(const raytrace::EnergyBudget& b) {
  py::dict d;
  d["emitted_W"] = b.emitted, d["absorbed_W"] = b.absorbed, d["escaped_W"] = b.escaped, d["detected_W"] = b.detected;
  d["relative_closure"] = b.closure();
  // Monte Carlo samples and deterministic terms that met a NaN or an infinity (dropped), by sensor index as emitter;
  // an empty list: none.
  d["non_finite_samples"] = py::cast(b.nonFinite);
  return d;
}

// A scene, shared by the results made from it (they keep it alive).
struct Scene {
  std::shared_ptr<const scenes::SceneDesc> d;
};

py::list sensorsOf(const scenes::SceneDesc& d) {
  py::list out;
  for (const auto& s : d.sensors) {
    py::dict e, r, x;
    e["intensity_W_sr"] = s.emitter.intensity_W_sr(), e["exponent"] = s.emitter.exponent();
    e["cutoff_deg"] = radToDeg(s.emitter.cutoff_rad()), e["radius_m"] = s.emitter.radius_m();
    e["position_m"] = vec3(s.emitterPosition());
    // A datasheet pattern: its normalised (angle_deg, value) rows; None for cos^m.
    auto table = [](const optics::AngularPattern* p) -> py::object {
      if (!p) return py::none();
      py::list rows;
      for (const auto& [a, v] : p->table()) rows.append(py::make_tuple(a, v));
      return rows;
    };
    e["pattern"] = table(s.emitter.pattern());
    e["pattern_90"] = table(s.emitter.pattern90());  // the plane phi = 90 deg of a two-plane pattern
    r["area_m2"] = s.receiver.area_m2(), r["exponent"] = s.receiver.exponent();
    r["pattern"] = table(s.receiver.pattern());
    r["pattern_90"] = table(s.receiver.pattern90());
    r["cutoff_deg"] = radToDeg(s.receiver.cutoff_rad()), r["responsivity_A_W"] = s.receiver.responsivity_A_W();
    r["position_m"] = vec3(s.receiverPosition());
    x["name"] = s.name, x["position_m"] = vec3(s.position_m), x["normal"] = vec3(s.normal);
    x["part"] = s.part == scenes::SensorPart::Both ? "both" : s.part == scenes::SensorPart::Emitter ? "emitter" : "receiver";
    x["emitter"] = s.emits() ? py::object(e) : py::none();
    x["receiver"] = s.receives() ? py::object(r) : py::none();
    out.append(x);
  }
  return out;
}

py::dict materialOf(const scenes::MaterialDesc& md) {
  py::dict m;
  m["model"] = scenes::materialName(md.model), m["reflectance"] = md.reflectance;
  if (!md.name.empty()) m["name"] = md.name;
  if (md.model == scenes::MaterialModel::Phong) m["exponent"] = md.exponent;
  if (md.model == scenes::MaterialModel::Cone) m["half_angle_deg"] = md.halfAngle_deg;
  if (md.model == scenes::MaterialModel::Measured) {
    m["file"] = md.file, m["file_path"] = md.filePath, m["format"] = md.table->format();
    m["albedo_max"] = md.table->albedoMax();
  }
  if (md.model == scenes::MaterialModel::Mixture) {
    py::list c;
    for (std::size_t k = 0; k < md.components.size(); ++k) {
      py::dict e = materialOf(md.components[k]);
      e["weight"] = md.weights[k];
      c.append(e);
    }
    m["components"] = c;
  }
  return m;
}

py::dict objectOf(const scenes::ObjectDesc& ob, const scenes::MaterialDesc& material) {
  py::dict o;
  o["shape"] = scenes::shapeName(ob.shape);
  o["radius_m"] = ob.radius_m();
  o["mesh"] = ob.mesh, o["mesh_path"] = ob.meshPath;
  o["position_m"] = vec3(ob.position_m), o["rotation_deg"] = vec3(ob.rotation_deg);
  o["anchor"] = scenes::anchorName(ob.anchor);
  o["material"] = materialOf(material);
  return o;
}

py::dict objectOf(const scenes::SceneDesc& d) {
  py::dict o = objectOf(d.object, d.material);
  o["index"] = d.trackedIndex;
  return o;
}

// The fixed objects, each as objectOf with its index in [[objects]].
py::list fixedObjectsOf(const scenes::SceneDesc& d) {
  py::list l;
  for (const auto& f : d.fixedObjects) {
    py::dict o = objectOf(f.object, f.material);
    o["index"] = f.index;
    l.append(o);
  }
  return l;
}

std::vector<Vec3> allOf(const scenes::PositionSet& s) {
  std::vector<Vec3> v;
  for (std::size_t i = 0; i < s.size(); ++i) v.push_back(s.at(i));
  return v;
}

struct Simulation {
  std::shared_ptr<const scenes::SceneDesc> d;  // with the options applied
  studies::SimulationResult r;
};

struct Calibration {
  localizer::CalibratedModel model;
  std::size_t usable = 0;
  double parametricRms = NAN;
  std::int64_t samples = 0;
};

struct Gap {
  std::shared_ptr<const scenes::SceneDesc> d;
  studies::GapResult r;
};

std::vector<Vec3> positionsArg(const std::optional<Array>& a, const scenes::PositionSet& fallback) {
  if (!a) return allOf(fallback);
  const auto info = a->request();
  if (info.ndim != 2 || info.shape[1] != 3) throw InputError("positions: expected shape (P, 3) in metres");
  std::vector<Vec3> v;
  const double* p = static_cast<const double*>(info.ptr);
  for (py::ssize_t i = 0; i < info.shape[0]; ++i) {
    v.emplace_back(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    if (!v.back().allFinite()) {
      std::ostringstream msg;
      msg << "positions[" << i << "]: expected finite coordinates in metres (got [" << p[3 * i] << ", " << p[3 * i + 1] << ", "
          << p[3 * i + 2] << "])";
      throw InputError(msg.str());
    }
  }
  return v;
}

// A parsed scene after the clearance check of the command line (studies::checkClearance):
// its warnings join the scene's.
Scene checked(scenes::SceneDesc d, bool allowOverlap) {
  for (auto& w : studies::checkClearance(d, allowOverlap)) d.warnings.push_back(std::move(w));
  return Scene{std::make_shared<const scenes::SceneDesc>(std::move(d))};
}

void bindScene(py::module_& m) {
  py::class_<Scene>(m, "Scene")
      .def_static(
          "_load",
          [](const std::string& path, const std::vector<std::string>& overrides, bool allowOverlap) {
            return checked(scenes::parseSceneFile(path, overrides), allowOverlap);
          },
          py::arg("path"), py::arg("overrides"), py::arg("allow_overlap") = false)
      .def_static(
          "_from_toml",
          [](const std::string& text, const std::string& path, const std::vector<std::string>& overrides, bool allowOverlap) {
            return checked(scenes::parseSceneString(text, path, overrides), allowOverlap);
          },
          py::arg("text"), py::arg("path"), py::arg("overrides"), py::arg("allow_overlap") = false)
      .def_property_readonly("path", [](const Scene& s) { return s.d->path; }, "The scene file as given.")
      .def_property_readonly("units", [](const Scene& s) { return std::string(scenes::unitName(s.d->units)); },
                             "The scene file's length unit (every array here is in metres).")
      .def_property_readonly("overrides", [](const Scene& s) { return s.d->overrides; }, "The --set overrides applied.")
      .def_property_readonly("sensors", [](const Scene& s) { return sensorsOf(*s.d); },
                             "The sensors: name, part (both, emitter or receiver), position_m, normal, emitter and receiver (None for the missing part; positions in metres).")
      .def_property_readonly("sensor_names", [](const Scene& s) { return studies::arrayOf(*s.d).names; })
      .def_property_readonly("object", [](const Scene& s) { return objectOf(*s.d); },
                             "The tracked object and its material (index: its place in [[objects]], 0 for [object]).")
      .def_property_readonly("fixed_objects", [](const Scene& s) { return fixedObjectsOf(*s.d); },
                             "The fixed objects of [[objects]] (list of dicts as object, each with its index), in file order.")
      .def_property_readonly("positions", [](const Scene& s) { return vectors(allOf(s.d->positions)); },
                             "The sweep ([positions]) as a (P, 3) array in metres.")
      .def_property_readonly("gap_positions", [](const Scene& s) { return vectors(allOf(s.d->gapSweep())); },
                             "The gap study's sweep ([gap], else [positions]), (P, 3) in metres.")
      .def_property_readonly("calibration_positions", [](const Scene& s) { return vectors(allOf(s.d->calibrationSweep())); },
                             "The calibration sweep ([calibration], else [positions]), (P, 3) in metres.")
      .def_property_readonly(
          "simulation",
          [](const Scene& s) {
            py::dict o;
            o["model"] = scenes::simulationModelName(s.d->simulation.model), o["gain"] = s.d->simulation.gain;
            o["samples"] = s.d->simulation.samples, o["max_bounces"] = s.d->simulation.maxBounces, o["seed"] = s.d->simulation.seed;
            o["sampler"] = scenes::samplerName(s.d->simulation.sampler);
            o["estimator"] = scenes::estimatorName(s.d->simulation.bidirectional);
            return o;
          },
          "[simulation]: model, gain, samples, max_bounces, seed, sampler, estimator.")
      .def_property_readonly("has_noise", [](const Scene& s) { return s.d->noise.has_value(); }, "True when the scene has [noise].")
      .def("check", [](const Scene& s) { return studies::sceneWarnings(*s.d); },
           "Builds the object (loads the mesh) and returns every warning of the scene and the mesh.")
      .def(
          "_simulate",
          [](const Scene& s, std::optional<std::string> model, std::optional<std::int64_t> samples, double target, int threads) {
            studies::SimulateOptions o;
            if (model) {
              o.model = scenes::parseSimulationModel(*model);
              if (!o.model) throw InputError("model: expected ideal-sum, ideal-product or raytrace (got \"" + *model + "\")");
            }
            o.samples = samples, o.targetRelError = target, o.threads = threads;
            o.progress = interruptible();
            auto sim = std::make_shared<Simulation>();
            sim->d = std::make_shared<const scenes::SceneDesc>(studies::withSimulateOptions(*s.d, o));
            py::gil_scoped_release release;
            sim->r = studies::simulate(*sim->d, o);
            return sim;
          },
          py::arg("model"), py::arg("samples"), py::arg("target_rel_error"), py::arg("threads"));
}

void bindSimulation(py::module_& m) {
  py::class_<Simulation, std::shared_ptr<Simulation>>(m, "Simulation",
                                                     "The result of Scene.simulate: every pair's power at every sweep position.")
      .def_property_readonly("power", [](const Simulation& s) { return cube(s.r.power, s.r.sensors); },
                             "(P, N, N) float64: receiver r's reading for emitter e at position i, W; NaN for a pair the scene does not measure.")
      .def_property_readonly("stderr", [](const Simulation& s) { return cube(s.r.stderr_, s.r.sensors); },
                             "(P, N, N) float64: the standard error of power (0 for the ideal models).")
      .def_property_readonly(
          "measured",
          [](const Simulation& s) -> py::object {
            if (!s.r.measured) return py::none();
            return cube(*s.r.measured, s.r.sensors);
          },
          "(P, N, N) float64: the scene's [noise] readings, or None without [noise].")
      .def_property_readonly("positions", [](const Simulation& s) { return vectors(s.r.positions); }, "(P, 3) float64, metres.")
      .def_property_readonly("model", [](const Simulation& s) { return std::string(scenes::simulationModelName(s.r.model)); },
                             "The simulation model used: ideal-sum, ideal-product or raytrace.")
      .def_property_readonly("samples", [](const Simulation& s) { return s.r.samples; }, "Monte Carlo samples per emitter and position.")
      .def_property_readonly(
          "samples_used",
          [](const Simulation& s) -> py::object {
            const raytrace::EnergyBudget& b = s.r.budget;
            if (b.sampleRuns == 0) return py::none();
            py::dict d;
            d["runs"] = b.sampleRuns, d["total"] = b.samples, d["min"] = b.samplesMin, d["max"] = b.samplesMax;
            return d;
          },
          "The Monte Carlo samples drawn (meta.json's samples_used): runs (position and emitter, and position and receiver "
          "with the bidirectional estimator), total, min and max per run; None when nothing was sampled.")
      .def_property_readonly("seconds", [](const Simulation& s) { return s.r.seconds; }, "Wall time of the simulation.")
      .def_property_readonly(
          "energy_budget",
          [](const Simulation& s) -> py::object {
            if (!s.r.budget.valid) return py::none();
            return budgetDict(s.r.budget);
          },
          "The Monte Carlo energy budget (diffuse materials, all positions and emitters), or None.")
      .def_property_readonly("_target_rel_error_missed_json",
                             [](const Simulation& s) -> py::object {
                               if (!(s.r.targetRelError > 0) || s.r.model != scenes::SimulationModel::Raytrace) return py::none();
                               return py::str(s.r.misses.json(*s.d));
                             })
      .def_property_readonly("_target_warning",
                             [](const Simulation& s) {
                               return studies::targetMissesSentence(*s.d, s.r.misses, s.r.positions.size() * s.d->pairCount(),
                                                                    s.r.targetRelError, s.r.samples);
                             })
      .def("csv", [](const Simulation& s) { return studies::measurementsCsv(*s.d, s.r); },
           "The measurement file as text: the bytes `glint simulate` writes.")
      .def(
          "to_csv",
          [](const Simulation& s, const std::filesystem::path& path) { writeOutputFile(path, studies::measurementsCsv(*s.d, s.r)); },
          py::arg("path"),
          "Writes the measurement file (atomically, refusing another writer of it: BlockingIOError): the bytes of `glint simulate`'s "
          "measurements.csv.");
}

localizer::Options localizerOptions(const std::string& model, const studies::NoiseChoice& noise) {
  localizer::Options o;
  const auto im = optics::parseIdealModel(model);
  if (!im) throw InputError("model: expected sum, product or a calibrated model (got \"" + model + "\")");
  o.model = *im;
  o.noise = noise.model;
  return o;
}

// cal: the model the run was against (its method's ok estimates on the box's faces are marked).
py::dict estimatesDict(const studies::LocalizeResult& r, std::size_t k, const studies::ArrayPlane& plane,
                       const localizer::CalibratedModel* cal) {
  const std::size_t np = r.positions.size();
  Array pos({py::ssize_t(np), py::ssize_t(3)}), residual(np), scale(np), fitP(np);
  py::array_t<bool> inPlane{py::ssize_t(np)}, onFace{py::ssize_t(np)};
  // Statuses as a numpy "<U16" array, written in place (no Python object per position).
  constexpr std::size_t kWidth = 16;
  py::array status(py::dtype("<U16"), std::vector<py::ssize_t>{py::ssize_t(np)});
  auto* chars = static_cast<char32_t*>(status.mutable_data());
  auto p = pos.mutable_unchecked<2>();
  for (std::size_t i = 0; i < np; ++i) {
    const localizer::Estimate& e = r.at(i, k);
    const bool ok = e.status == localizer::Status::Ok;
    for (int c = 0; c < 3; ++c) p(py::ssize_t(i), c) = ok ? e.position[c] : NAN;
    residual.mutable_at(py::ssize_t(i)) = ok ? e.residual : NAN;
    scale.mutable_at(py::ssize_t(i)) = ok ? e.scale : NAN;
    fitP.mutable_at(py::ssize_t(i)) = ok ? e.fitP : NAN;
    inPlane.mutable_at(py::ssize_t(i)) = ok && plane.holds(e.position);
    onFace.mutable_at(py::ssize_t(i)) = ok && cal && cal->onFace(e.position);
    const char* name = localizer::statusName(e.status);
    for (std::size_t c = 0; c < kWidth; ++c) chars[i * kWidth + c] = *name ? char32_t(*name++) : U'\0';
  }
  py::dict notes;  // why, at each position that is not ok
  for (std::size_t i = 0; i < np; ++i)
    if (const localizer::Estimate& e = r.at(i, k); e.status != localizer::Status::Ok) notes[py::int_(i)] = e.note;
  py::dict d;
  d["method"] = r.methods[k];
  d["position"] = pos, d["status"] = status, d["residual"] = residual, d["scale"] = scale, d["notes"] = notes;
  d["in_plane"] = inPlane, d["on_box_face"] = onFace, d["fit_p"] = fitP;
  return d;
}

void bindLocalize(py::module_& m) {
  m.def(
      "_localize",
      [](const Scene& s, const Array& power, std::optional<Array> stderr_, std::vector<std::string> methods,
         std::optional<std::string> gain, const std::string& model, const Calibration* cal, std::optional<std::string> noise,
         int threads) {
        const localizer::Array a = studies::arrayOf(*s.d);
        const Eigen::MatrixXd P = flat(power, a.size(), "power");
        std::optional<Eigen::MatrixXd> E;
        if (stderr_) E = standardErrors(*stderr_, a.size());
        studies::NoiseChoice nc;
        if (noise) nc = studies::parseNoiseChoice("noise", *noise, *s.d);
        if (nc.scene) {
          if (!E) E = Eigen::MatrixXd::Zero(P.rows(), P.cols());
          studies::weighBySceneNoise(*s.d, P, *E);
        }
        studies::LocalizeOptions o;
        o.options = localizerOptions(model, nc);
        // The gain as `glint localize --gain` takes it; the caller's model is not changed.
        std::optional<studies::GainSetting> g;
        if (gain) g = studies::parseGain("gain", *gain);
        std::optional<localizer::CalibratedModel> calGain;
        if (cal && g) calGain = cal->model;
        studies::applyGain(g, s.d->simulation.gain, calGain ? &*calGain : nullptr, o.options);
        o.methods = studies::chooseMethods("method", methods);
        o.calibrated = calGain ? &*calGain : cal ? &cal->model : nullptr;
        o.threads = threads;
        if (cal) studies::checkModelFor(cal->model, a, "model");
        studies::LocalizeResult r;
        {
          py::gil_scoped_release release;
          r = studies::localizeArrays(a, P, E ? &*E : nullptr, o);
        }
        py::list out;
        const studies::ArrayPlane plane(a);
        for (std::size_t k = 0; k < r.methods.size(); ++k) out.append(estimatesDict(r, k, plane, o.calibrated));
        std::vector<std::string> notices = studies::localizeWarnings(a, o.calibrated, r);
        if (cal)
          if (std::string w = studies::modelSceneWarning(cal->model, *s.d, "model"); !w.empty()) notices.insert(notices.begin(), std::move(w));
        if (std::string w = leftOutReadings(P, a.size()); !w.empty()) notices.insert(notices.begin(), std::move(w));
        return py::make_tuple(out, notices);
      },
      py::arg("scene"), py::arg("power"), py::arg("stderr"), py::arg("methods"), py::arg("gain"), py::arg("model"), py::arg("calibrated"),
      py::arg("noise"), py::arg("threads"));
}

void bindCalibration(py::module_& m) {
  py::class_<Calibration, std::shared_ptr<Calibration>>(
      m, "CalibratedModel", "A calibrated forward model (glint.calibrate, glint calibrate): each pair's power over the working volume.")
      .def_static(
          "load",
          [](const std::filesystem::path& path) {
            auto c = std::make_shared<Calibration>();
            c->model = localizer::loadCalibratedModel(path.string());
            const std::size_t n = c->model.size();
            for (std::size_t k = 0; k < n * n; ++k) c->usable += c->model.usable(k);
            return c;
          },
          py::arg("path"), "Reads a model file written by `glint calibrate` or CalibratedModel.save.")
      .def_property_readonly(
          "form", [](const Calibration& c) { return std::string(c.model.form == localizer::CalibratedModel::Form::Table ? "table" : "parametric"); },
          "table (a field on the calibration grid) or parametric (eq. 1 with cosines and exponents).")
      .def_property_readonly("provenance", [](const Calibration& c) { return c.model.provenance; }, "Scene, seed, samples and positions it came from.")
      .def_property_readonly("sensor_names", [](const Calibration& c) { return c.model.names; }, "The sensors of the pairs, in order.")
      .def_property_readonly("usable_pairs", [](const Calibration& c) { return c.usable; }, "Pairs that saw the object on the calibration sweep.")
      .def_property_readonly("samples", [](const Calibration& c) { return c.samples; }, "Samples per emitter of the calibration sweep (0 when loaded).")
      .def_property_readonly("parametric_rms_ln_residual", [](const Calibration& c) { return c.parametricRms; },
                             "How well eq. 1 with cosines (the parametric form) describes the calibration data.")
      .def_property_readonly(
          "model_error",
          [](const Calibration& c) {
            const std::size_t n = c.model.size();
            Array out({py::ssize_t(n), py::ssize_t(n)});
            for (std::size_t k = 0; k < n * n; ++k)
              out.mutable_at(py::ssize_t(k / n), py::ssize_t(k % n)) =
                  !c.model.usable(k) ? NAN : c.model.modelErrorOf(k);
            return out;
          },
          "(N, N) [emitter, receiver]: each pair's relative error of the model that the Monte Carlo errors do not explain "
          "(the model file's rel_model_error: held-out positions for the table, the fit's residuals for the parametric "
          "form); NaN for pairs the model cannot use.")
      .def("json", [](const Calibration& c) { return localizer::calibratedModelJson(c.model); }, "The model file's text.")
      .def(
          "save",
          [](const Calibration& c, const std::filesystem::path& path) { writeOutputFile(path, localizer::calibratedModelJson(c.model)); },
          py::arg("path"), "Writes the model file (the bytes `glint calibrate --out` writes; atomically, as Simulation.to_csv).")
      .def(
          "log_power",
          [](const Calibration& c, const Array& positions) {
            const auto p = positionsArg(positions, scenes::PositionSet::fromList({}));
            const std::size_t n = c.model.size();
            Eigen::MatrixXd L(Eigen::Index(p.size()), Eigen::Index(n * n));
            for (std::size_t i = 0; i < p.size(); ++i)
              for (std::size_t k = 0; k < n * n; ++k) L(Eigen::Index(i), Eigen::Index(k)) = c.model.usable(k) ? c.model.logPower(k, p[i]) : NAN;
            return cube(L, n);
          },
          py::arg("positions"), "ln P of every pair at each position (P, N, N); NaN for pairs the model cannot use.");
  m.def(
      "_calibrate",
      [](const Scene& s, const std::string& form, std::optional<std::int64_t> samples, const std::string& gain, int threads) {
        if (form != "table" && form != "parametric") throw InputError("form: expected table or parametric (got \"" + form + "\")");
        const bool gainKnown = !studies::parseGain("gain", gain, false).unknown();
        scenes::SceneDesc d = *s.d;
        if (samples) d.calibrationSamples = *samples;
        studies::CalibrateOptions o;
        o.form = form == "table" ? localizer::CalibratedModel::Form::Table : localizer::CalibratedModel::Form::Parametric;
        o.gainKnown = gainKnown;
        o.threads = threads;
        o.progress = interruptible();
        auto c = std::make_shared<Calibration>();
        py::gil_scoped_release release;
        studies::CalibrationResult r = studies::runCalibration(d, o);
        c->model = std::move(r.model), c->usable = r.usable, c->parametricRms = r.parametricRmsLnResidual, c->samples = r.samples;
        return c;
      },
      py::arg("scene"), py::arg("form"), py::arg("samples"), py::arg("gain"), py::arg("threads"));
}

void bindGap(py::module_& m) {
  py::class_<Gap, std::shared_ptr<Gap>>(m, "GapResult", "The gap study's result (glint.gap): the arrays and the summary of glint gap.")
      .def_property_readonly(
          "array",
          [](const Gap& g) {
            const std::string bytes = studies::gapNpy(g.r);
            const auto& r = g.r;
            const std::size_t kf = studies::gapNpyFields().size();
            Array a({py::ssize_t(r.positions.size()), py::ssize_t(r.inputs.size()), py::ssize_t(r.models.size()),
                     py::ssize_t(r.methods.size()), py::ssize_t(kf)});
            const std::size_t header = bytes.size() - std::size_t(a.size()) * sizeof(double);
            std::memcpy(a.mutable_data(), bytes.data() + header, std::size_t(a.size()) * sizeof(double));
            return a;
          },
          "gap.npy as an array (position, input, model, method, field); NaN where a method did not run or failed.")
      .def_property_readonly("positions", [](const Gap& g) { return vectors(g.r.positions); }, "The gap sweep, (P, 3) metres.")
      .def_property_readonly("inputs", [](const Gap& g) {
        std::vector<std::string> v;
        for (auto i : g.r.inputs) v.push_back(studies::gapInputName(i));
        return v;
      }, "The input axis: ideal, raytrace and (with [noise]) noisy.")
      .def_property_readonly("models", [](const Gap& g) {
        std::vector<std::string> v;
        for (const auto& mo : g.r.models) v.push_back(mo.name());
        return v;
      }, "The model axis: the assumed ideal laws, then calibrated when a model was given.")
      .def_property_readonly("methods", [](const Gap& g) { return g.r.methods; }, "The method axis.")
      .def_property_readonly("fields", [](const Gap&) { return studies::gapNpyFields(); }, "The names of array's last axis (ok, x, y, z, error_x, ...).")
      .def_property_readonly("power", [](const Gap& g) { return cube(g.r.power, g.r.sensors.size()); }, "The ray-traced powers (P, N, N).")
      .def_property_readonly("stderr", [](const Gap& g) { return cube(g.r.stderr_, g.r.sensors.size()); },
                             "The standard errors of the ray-traced powers (P, N, N).")
      .def("_summary_json", [](const Gap& g) { return studies::gapSummaryJson(g.r); })
      .def_property_readonly("_warnings", [](const Gap& g) { return studies::gapWarnings(g.r); })
      .def("summary_markdown", [](const Gap& g) { return studies::gapSummaryMarkdown(g.r); }, "summary.md's text.")
      .def(
          "write", [](const Gap& g, const std::filesystem::path& dir) { studies::writeGapFiles(*g.d, g.r, dir.string()); }, py::arg("dir"),
          "Writes gap.csv, gap.npy, pairs.csv, summary.json and summary.md into dir (the bytes `glint gap --out dir` writes).");
  m.def(
      "_gap",
      [](const Scene& s, std::vector<std::string> methods, std::vector<std::string> models, const Calibration* cal,
         const std::string& calFile, const std::string& gain, int threads) {
        studies::GapOptions o;
        o.gain = studies::parseGain("gain", gain);
        o.methods = studies::chooseMethods("methods", methods);
        o.models.clear();
        for (const auto& name : models) {
          const auto im = optics::parseIdealModel(name);
          if (!im) throw InputError("models: unknown model \"" + name + "\" (expected sum, product)");
          o.models.push_back(*im);
        }
        if (o.models.empty()) throw InputError("models: no model given");
        if (cal) {
          o.calibrated = cal->model;
          o.calibratedFile = calFile;
        }
        o.threads = threads;
        o.progress = interruptible();
        auto g = std::make_shared<Gap>();
        g->d = s.d;
        py::gil_scoped_release release;
        g->r = studies::runGap(*s.d, o);
        return g;
      },
      py::arg("scene"), py::arg("methods"), py::arg("models"), py::arg("calibrated"), py::arg("calibrated_file"), py::arg("gain"), py::arg("threads"));
}

void bindCrlbLayout(py::module_& m) {
  m.def(
      "_crlb",
      [](const Scene& s, std::optional<Array> positions, const std::string& noise, std::optional<bool> gainUnknown, const std::string& model,
         const Calibration* cal) {
        const studies::NoiseChoice nc = studies::parseNoiseChoice("noise", noise, *s.d);
        const localizer::Array a = studies::arrayOf(*s.d);
        if (cal) studies::checkModelFor(cal->model, a, "model");
        const auto im = optics::parseIdealModel(model);
        if (!im) throw InputError("model: expected sum, product or a calibrated model (got \"" + model + "\")");
        const studies::CrlbOptions o = studies::crlbOptionsOf(*s.d, nc, gainUnknown, *im, cal ? &cal->model : nullptr);
        const studies::CrlbResult r = studies::crlbOver(a, positionsArg(positions, s.d->positions), o);
        const py::ssize_t np = py::ssize_t(r.positions.size());
        Array cov({np, py::ssize_t(3), py::ssize_t(3)}), st(np), gdop(np);
        py::array_t<bool> ok(np);
        py::list notes;
        auto c = cov.mutable_unchecked<3>();
        for (py::ssize_t i = 0; i < np; ++i) {
          const auto& b = r.bounds[std::size_t(i)];
          for (int a = 0; a < 3; ++a)
            for (int q = 0; q < 3; ++q) c(i, a, q) = b.ok ? b.cov(a, q) : NAN;
          st.mutable_at(i) = b.ok ? b.sqrtTrace : NAN;
          gdop.mutable_at(i) = std::isfinite(b.gdop) ? b.gdop : NAN;  // crlb.csv's gdop: the geometry alone
          ok.mutable_at(i) = b.ok;
          notes.append(b.note);
        }
        py::dict d;
        d["positions"] = vectors(r.positions), d["cov"] = cov, d["sqrt_trace"] = st, d["gdop"] = gdop, d["ok"] = ok;
        d["note"] = py::array(notes);
        std::string w = studies::crlbGainWarning(*s.d, o);
        if (cal && w.empty()) w = studies::modelSceneWarning(cal->model, *s.d, "model");
        d["_warning"] = w;
        return d;
      },
      py::arg("scene"), py::arg("positions"), py::arg("noise"), py::arg("gain_unknown"), py::arg("model"), py::arg("calibrated"));
  m.def(
      "_layout_analyze",
      [](const Scene& s, std::optional<std::string> out) {
        const studies::LayoutAnalysis L = studies::analyzeLayout(*s.d);
        if (out) studies::writeLayoutFiles(L, *out);
        const py::ssize_t np = py::ssize_t(L.positions.size());
        Array meas({np, py::ssize_t(6)});
        auto q = meas.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < np; ++i) {
          const auto& x = L.measures[std::size_t(i)];
          const double v[6] = {x.minAngle, x.medianAngle, x.crlb, x.gdop, x.esProduct, x.esVolume};
          for (int k = 0; k < 6; ++k) q(i, k) = v[k];
        }
        py::list tri;
        for (const auto& t : L.triangles) {
          py::dict dt;
          dt["sensors"] = std::vector<std::string>{L.names[std::size_t(t.idx[0])], L.names[std::size_t(t.idx[1])], L.names[std::size_t(t.idx[2])]};
          dt["centre_m"] = std::vector<double>{t.centre.x(), t.centre.y()};
          dt["radius_m"] = t.radius;
          tri.append(dt);
        }
        py::dict d;
        d["positions"] = vectors(L.positions), d["measures"] = meas;
        d["fields"] = std::vector<std::string>{"min_curve_angle_deg", "median_curve_angle_deg", "crlb_sqrt_trace_m", "gdop", "es_product", "es_volume"};
        d["centre_coincidence"] = L.coincidence, d["degenerate"] = L.degenerate, d["triangles"] = tri;
        d["crlb_singular_positions"] = L.singular;
        d["crlb_worst_m"] = L.singular ? py::object(py::none()) : py::object(py::float_(L.worstCrlb));
        d["crlb_mean_m"] = L.meanCrlb, d["min_curve_angle_deg"] = L.minAngle;
        return d;
      },
      py::arg("scene"), py::arg("out"));
}

void bindRender(py::module_& m) {
  m.def(
      "_render",
      [](const Scene& s, int width, int height, std::vector<std::string> camera, std::vector<std::string> show, std::size_t position,
         int supersample, const std::string& background, bool lobes, bool labels, std::optional<std::string> pair, int rays, int threads) {
        const scenes::SceneDesc& d = *s.d;
        studies::checkSweepIndex("position", position, d);
        if (width < 16 || height < 16 || width > 8192 || height > 8192) throw InputError("width, height: 16 to 8192 pixels");
        if (supersample < 1 || supersample > 4 || std::max(width, height) * supersample > 16384)
          throw InputError("supersample: 1 to 4, and the supersampled image within 16384 pixels");
        studies::OverlayRequest req = studies::parseShow(show);
        req.raysPerEmitter = rays;
        if (d.sensors.size() < 2) req.receiver = 0;
        if (pair) studies::parsePair(d, *pair, req);
        render::SnapshotOptions so;
        so.width = width, so.height = height, so.supersample = supersample;
        so.background = studies::parseColour("background", background);
        so.lobes = lobes, so.labels = labels;
        render::Image img;
        {
          py::gil_scoped_release release;
          const scenes::ObjectGeometry g = scenes::buildObject(d);
          const Vec3 pos = d.positions.at(position);
          if (!camera.empty()) so.camera = studies::parseCamera(camera, render::defaultCamera(d, g, pos, double(width) / height), d.units, "camera");
          render::Overlays ov;
          if (req.rays || req.spheroid || req.curves || req.estimates)
            ov = studies::makeOverlays(d, g, position, pos, studies::readingsAt(d, position, pos, threads), req);
          img = render::renderSnapshot(d, g, pos, so, ov);
        }
        py::array_t<std::uint8_t> a({py::ssize_t(img.height), py::ssize_t(img.width), py::ssize_t(3)});
        auto o = a.mutable_unchecked<3>();
        for (int y = 0; y < img.height; ++y)
          for (int x = 0; x < img.width; ++x) {
            const render::Rgba c = img.at(x, y);
            o(y, x, 0) = c.r, o(y, x, 1) = c.g, o(y, x, 2) = c.b;
          }
        return a;
      },
      py::arg("scene"), py::arg("width"), py::arg("height"), py::arg("camera"), py::arg("show"), py::arg("position"), py::arg("supersample"),
      py::arg("background"), py::arg("lobes"), py::arg("labels"), py::arg("pair"), py::arg("rays"), py::arg("threads"));
  m.def(
      "read_png",
      [](const std::filesystem::path& path) {
        const render::Image img = render::readPng(path.string());
        py::array_t<std::uint8_t> a({py::ssize_t(img.height), py::ssize_t(img.width), py::ssize_t(4)});
        std::memcpy(a.mutable_data(), img.rgba.data(), img.rgba.size());
        return a;
      },
      py::arg("path"), "Any 8-bit PNG as an (H, W, 4) uint8 RGBA array.");
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "glint's C++ core (use the glint package).";
  auto inputError = py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  inputError.attr("__doc__") =
      "Bad input (a ValueError): the message names the file, line, column and key, or the argument, as the command line's "
      "exit-2 message does (docs/errors.md).";
  inputError.attr("__module__") = "glint";  // tracebacks say glint.InputError, the name users catch
  // A runtime failure of the operating system (a full disk, an output folder that cannot be
  // written or that another run holds) is Python's OSError with its errno: OSError(errno,
  // message) picks the subclass (FileNotFoundError, PermissionError, BlockingIOError, ...).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const OsError& e) {
      py::object err = py::reinterpret_steal<py::object>(PyObject_CallFunction(PyExc_OSError, "is", e.code(), e.what()));
      if (err) PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(err.ptr())), err.ptr());
    }
  });
  m.attr("__version__") = studies::glintVersion();
  bindScene(m);
  bindSimulation(m);
  bindLocalize(m);
  bindCalibration(m);
  bindGap(m);
  bindCrlbLayout(m);
  bindRender(m);
}
