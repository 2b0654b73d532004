#include "glint/studies/localize.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <filesystem>
#include <unordered_map>
#include <charconv>
#include <cmath>
#include <memory>
#include <mutex>
#include <sstream>

#include "glint/localizer/hanebeck_set.h"
#include "glint/localizer/methods.h"
#include "glint/optics/error.h"
#include "glint/optics/memory.h"
#include "glint/raytrace/sweep.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"

namespace glint::studies {

localizer::NoiseModel parseNoise(const std::string& flag, const std::string& text) {
  localizer::NoiseModel n;
  const auto eq = text.find('=');
  const std::string kind = text.substr(0, eq == std::string::npos ? 0 : eq);
  const std::optional<double> number = finiteNumber(text.substr(eq + 1));
  if (!number) throw InputError(flag + " " + text + ": expected rel=NUMBER or abs=NUMBER");
  const double v = *number;
  if (!(v > 0)) throw InputError(flag + " " + text + ": the noise level must be > 0");
  if (kind == "rel") n.rel = v;
  else if (kind == "abs") n.abs = v;
  else throw InputError(flag + " " + text + ": expected rel=NUMBER or abs=NUMBER");
  return n;
}

NoiseChoice parseNoiseChoice(const std::string& flag, const std::string& text, const scenes::SceneDesc& d) {
  NoiseChoice c;
  if (text != "scene") {
    if (text.rfind("rel=", 0) != 0 && text.rfind("abs=", 0) != 0)
      throw InputError(flag + " " + text + ": expected rel=NUMBER, abs=NUMBER or scene");
    c.model = parseNoise(flag, text);
    return c;
  }
  if (!d.noise)
    throw InputError(flag + " scene: " + d.path + " has no [noise] table to weigh the readings by (docs/scene-format.md)");
  c.scene = true;
  return c;
}

double sceneNoiseSigma(const scenes::SceneDesc& d, std::size_t r, double reading, double se) {
  const double s = raytrace::noisySigma(d, r, reading);
  return std::isfinite(se) && se > 0 ? std::hypot(se, s) : s;
}

localizer::SigmaOfReading sceneReadingSigma(const scenes::SceneDesc& d) {
  GLINT_CHECK(d.noise.has_value(), "sceneReadingSigma without [noise]");
  return [&d](std::size_t r, double P) { return sceneNoiseSigma(d, r, P, 0.0); };
}

void weighBySceneNoise(const scenes::SceneDesc& d, localizer::MeasurementSet& set) {
  for (localizer::Measurements& m : set.data)
    for (Eigen::Index e = 0; e < m.power.rows(); ++e)
      for (Eigen::Index r = 0; r < m.power.cols(); ++r)
        if (std::isfinite(m.power(e, r))) m.stderr_(e, r) = sceneNoiseSigma(d, std::size_t(r), m.power(e, r), m.stderr_(e, r));
}

void weighBySceneNoise(const scenes::SceneDesc& d, const Eigen::MatrixXd& power, Eigen::MatrixXd& stderr_) {
  const auto n = Eigen::Index(d.sensors.size());
  GLINT_CHECK(power.cols() == n * n && stderr_.rows() == power.rows() && stderr_.cols() == power.cols(),
              "weighBySceneNoise: shapes");
  for (Eigen::Index i = 0; i < power.rows(); ++i)
    for (Eigen::Index k = 0; k < power.cols(); ++k)
      if (std::isfinite(power(i, k))) stderr_(i, k) = sceneNoiseSigma(d, std::size_t(k % n), power(i, k), stderr_(i, k));
}

std::string GainSetting::text() const {
  if (kind == Kind::Unknown) return "unknown";
  if (kind == Kind::Known) return "known";
  return num(value);
}

GainSetting parseGain(const std::string& flag, const std::string& text, bool allowValue) {
  GainSetting g;
  if (text == "unknown") return g;
  if (text == "known") {
    g.kind = GainSetting::Kind::Known;
    return g;
  }
  const std::string expected = allowValue ? "expected unknown, known or a positive number" : "expected unknown or known";
  if (!allowValue) throw InputError(flag + " " + text + ": " + expected);
  const std::optional<double> number = finiteNumber(text);
  if (!number || !(*number > 0)) throw InputError(flag + " " + text + ": " + expected);
  g.value = *number;
  g.kind = GainSetting::Kind::Value;
  return g;
}

void applyGain(const std::optional<GainSetting>& given, double sceneGain, localizer::CalibratedModel* cal,
               localizer::Options& o) {
  if (!given) return;
  if (cal) cal->gainKnown = false;  // the setting, not the model, says what is known
  if (given->kind == GainSetting::Kind::Value) o.gain = given->value;
  if (given->kind == GainSetting::Kind::Known) o.gain = cal ? 1.0 : sceneGain;
}

namespace {

constexpr const char* kCalibratedMethod = "calibrated";  // the method column of a run against a calibrated model

// The methods of a run: the calibrated model alone, or the chosen methods.
std::vector<localizer::Method> runMethods(const LocalizeOptions& o) {
  std::vector<localizer::Method> out;
  if (o.calibrated) {
    const localizer::CalibratedModel* cm = o.calibrated;
    localizer::Method m;
    m.name = kCalibratedMethod;
    m.run = [cm](const localizer::Array& a, const localizer::Measurements& ms, const localizer::Options& op) {
      return localizer::locateCalibrated(*cm, a, ms, op);
    };
    m.models = {localizer::ForwardModel::Sum, localizer::ForwardModel::Product};
    m.closedForm = false;
    m.idealModel = false;
    out.push_back(m);
    return out;
  }
  if (o.methods.empty()) return localizer::methods();
  for (const auto* m : o.methods) out.push_back(*m);
  return out;
}

// `at(i)`: the measurements of position i (a reference, or a value made on the spot).
template <class At>
LocalizeResult run(const localizer::Array& a, std::size_t count, const At& at, const LocalizeOptions& o) {
  const std::vector<localizer::Method> methods = runMethods(o);
  LocalizeResult r;
  for (const auto& m : methods) r.methods.push_back(m.name);
  r.truth.reserve(count);
  r.estimates.reserve(count * methods.size());
  adviseHugePages(r.truth);
  adviseHugePages(r.estimates);
  r.truth.resize(count);
  r.estimates.resize(count * methods.size());
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 64), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t i = range.begin(); i < range.end(); ++i) {
        const auto& m = at(i);  // no copy when `at` returns a reference
        r.truth[i] = m.truth;
        for (std::size_t k = 0; k < methods.size(); ++k) r.estimates[i * methods.size() + k] = methods[k].locate(a, m, o.options);
      }
    });
  });
  for (const auto& e : r.estimates) r.ok += e.status == localizer::Status::Ok;
  return r;
}

}  // namespace

LocalizeResult localizeSet(const localizer::Array& a, const localizer::MeasurementSet& set, const LocalizeOptions& o) {
  LocalizeResult r = run(a, set.positions.size(), [&](std::size_t i) -> const localizer::Measurements& { return set.data[i]; }, o);
  r.positions = set.positions;
  return r;
}

LocalizeResult localizeArrays(const localizer::Array& a, const Eigen::MatrixXd& power, const Eigen::MatrixXd* stderr_,
                              const LocalizeOptions& o) {
  const auto n = Eigen::Index(a.size());
  if (power.cols() != n * n) throw InputError("power: expected " + std::to_string(n * n) + " readings per position (got " +
                                              std::to_string(power.cols()) + ")");
  if (stderr_ && (stderr_->rows() != power.rows() || stderr_->cols() != power.cols()))
    throw InputError("stderr: expected the shape of power");
  LocalizeResult r = run(
      a, std::size_t(power.rows()),
      [&](std::size_t i) {
        localizer::Measurements m(a.size());
        for (Eigen::Index e = 0; e < n; ++e)
          for (Eigen::Index q = 0; q < n; ++q) {
            m.power(e, q) = power(Eigen::Index(i), e * n + q);
            if (stderr_) m.stderr_(e, q) = (*stderr_)(Eigen::Index(i), e * n + q);
          }
        return m;
      },
      o);
  for (std::size_t i = 0; i < std::size_t(power.rows()); ++i) r.positions.push_back(i);
  return r;
}

namespace {

// The estimates.csv rows of positions [begin, end).
void appendEstimateRows(std::string& text, const LocalizeResult& r, bool truth, std::size_t begin, std::size_t end) {
  char index[24];
  for (std::size_t i = begin; i < end; ++i)
    for (std::size_t k = 0; k < r.methods.size(); ++k) {
      const localizer::Estimate& e = r.at(i, k);
      const bool ok = e.status == localizer::Status::Ok;
      text.append(index, std::to_chars(index, index + sizeof index, r.positions[i]).ptr);
      ((text += ',') += r.methods[k]) += ',';
      text += localizer::statusName(e.status);
      text += ',';
      if (ok) {
        for (const double v : {e.position.x(), e.position.y(), e.position.z(), e.scale}) appendNum(text, v), text += ',';
        appendNum(text, e.residual);
      } else {
        text += ",,,,";
      }
      if (!truth) {
      } else if (r.truth[i]) {
        const Vec3& t = *r.truth[i];
        for (const double v : {t.x(), t.y(), t.z()}) text += ',', appendNum(text, v);
        text += ',';
        if (ok) appendNum(text, (e.position - t).norm());
      } else {
        text += ",,,,";
      }
      text += '\n';
    }
}

}  // namespace

void writeEstimatesCsv(const LocalizeResult& r, int threads, const std::function<void(std::string_view)>& write) {
  // Readings without the truth (a real board's) get no truth and no error columns.
  const bool truth = std::any_of(r.truth.begin(), r.truth.end(), [](const auto& t) { return t.has_value(); });
  write(std::string("position,method,status,x,y,z,scale,residual") + (truth ? ",true_x,true_y,true_z,error" : "") + "\n");
  // Blocks of positions formatted in parallel and written in order: the same bytes for any
  // thread count. A block's buffer goes back to the pool once written.
  constexpr std::size_t kBlock = 4096;
  const std::size_t blocks = (r.positions.size() + kBlock - 1) / kBlock;
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  std::vector<std::unique_ptr<std::string>> owned;
  std::vector<std::string*> free;
  std::mutex mu;
  std::size_t next = 0;
  auto source = [&](tbb::flow_control& fc) -> std::size_t {
    if (next >= blocks) fc.stop();
    return next++;
  };
  auto format = [&](std::size_t b) {
    std::string* text = nullptr;
    {
      const std::lock_guard lock(mu);
      if (free.empty()) owned.push_back(std::make_unique<std::string>()), free.push_back(owned.back().get());
      text = free.back();
      free.pop_back();
    }
    text->clear();
    text->reserve(kBlock * r.methods.size() * 200);
    appendEstimateRows(*text, r, truth, b * kBlock, std::min(r.positions.size(), (b + 1) * kBlock));
    return text;
  };
  auto sink = [&](std::string* text) {
    write(*text);
    const std::lock_guard lock(mu);
    free.push_back(text);
  };
  arena.execute([&] {
    tbb::parallel_pipeline(std::size_t(2 * arena.max_concurrency()),
                           tbb::make_filter<void, std::size_t>(tbb::filter_mode::serial_in_order, source) &
                               tbb::make_filter<std::size_t, std::string*>(tbb::filter_mode::parallel, format) &
                               tbb::make_filter<std::string*, void>(tbb::filter_mode::serial_in_order, sink));
  });
}

std::string estimatesCsv(const LocalizeResult& r, int threads) {
  std::string text;
  writeEstimatesCsv(r, threads, [&](std::string_view part) { text += part; });
  return text;
}

std::string ellipsoidsCsv(const localizer::Array& a, const localizer::MeasurementSet& set, const localizer::Options& o,
                          double boundSigmas, std::string* warning) {
  std::ostringstream et;
  et << "position,x,y,z,s_xx,s_xy,s_xz,s_yy,s_yz,s_zz,d_point,d_plane,hypothesis\n";
  for (std::size_t i = 0; i < set.positions.size(); ++i) {
    const auto& m = set.data[i];
    const localizer::Estimate e = localizer::locateHanebeck(a, m, o);
    const localizer::HanebeckSet hs = localizer::hanebeckErrorSet(a, m, o, e, boundSigmas);
    et << set.positions[i] << ",";
    if (e.status == localizer::Status::Ok)
      et << num(e.position.x()) << "," << num(e.position.y()) << "," << num(e.position.z()) << ",";
    else
      et << ",,,";
    if (hs.ok) {
      const auto& S = hs.Spsi;
      et << num(S(0, 0)) << "," << num(S(0, 1)) << "," << num(S(0, 2)) << "," << num(S(1, 1)) << "," << num(S(1, 2)) << ","
         << num(S(2, 2)) << ",";
    } else {
      et << ",,,,,,";
    }
    const bool have = hs.note.empty() || hs.note == "the point model has no estimate" ||
                      hs.note == "the estimator is not differentiable here";
    if (have) et << num(hs.dPoint) << "," << num(hs.dPlane) << "," << hs.hypothesis;
    else et << ",,";
    et << "\n";
    if (!have && i == 0 && warning) *warning = hs.note;
  }
  return et.str();
}

CrlbOptions crlbOptionsOf(const scenes::SceneDesc& d, const NoiseChoice& noise, std::optional<bool> gainUnknown,
                          localizer::ForwardModel model, const localizer::CalibratedModel* cal) {
  CrlbOptions co;
  if (noise.model) co.noise = *noise.model;
  else co.sigma = sceneReadingSigma(d);
  co.model = model;
  co.calibrated = cal;
  co.gainUnknown = gainUnknown.value_or(!(cal && cal->gainKnown));
  co.gain = d.simulation.gain;
  return co;
}

CrlbOptions crlbOptionsFor(const scenes::SceneDesc& d, const std::string& noise, const std::string& gain, const std::string& model,
                           std::optional<localizer::CalibratedModel>& cal) {
  const NoiseChoice nc = parseNoiseChoice("--noise", noise, d);
  cal.reset();
  const auto ideal = optics::parseIdealModel(model);
  if (!ideal && std::filesystem::exists(model)) cal = loadModelFor(model, arrayOf(d));
  else if (!ideal) throw InputError("--model " + model + ": expected sum, product or a calibrated model file (no such file)");
  std::optional<bool> unknown;
  if (!gain.empty()) unknown = parseGain("--gain", gain, false).unknown();
  return crlbOptionsOf(d, nc, unknown, ideal.value_or(localizer::ForwardModel::Sum), cal ? &*cal : nullptr);
}

std::string defaultGainSentence(const scenes::SceneDesc& d, localizer::ForwardModel model) {
  if (!d.noise || d.simulation.gainGiven || d.positions.size() == 0) return {};
  const localizer::SigmaOfReading sigma = sceneReadingSigma(d);
  const double gain = d.simulation.gain;
  const Vec3 p = d.positions.at(0);
  std::vector<std::pair<double, double>> powers;  // (P, sigma / P) of every measured pair
  for (std::size_t e = 0; e < d.sensors.size(); ++e)
    for (std::size_t r = 0; r < d.sensors.size(); ++r) {
      if (!d.measured(e, r)) continue;
      const double P = raytrace::idealPower(d, model, p, e, r);
      if (std::isfinite(P) && P > 0) powers.push_back({P, sigma(r, P) / P});
    }
  if (powers.empty()) return {};
  std::sort(powers.begin(), powers.end());
  const auto& [P, rel] = powers[powers.size() / 2];
  const bool sum = model == localizer::ForwardModel::Sum;
  auto g3 = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", v);
    return std::string(b);
  };
  return std::string("the scene's [noise] on the ideal ") + (sum ? "sum" : "product") + " model at simulation.gain = " + g3(gain) +
         " W m^" + (sum ? "2" : "4") + ", the default, not a board's gain: its powers are about " + g3(P) +
         " W at the first position (median pair), where the photodiode's noise is " + g3(rel) + " of the power";
}

std::string crlbGainWarning(const scenes::SceneDesc& d, const CrlbOptions& o) {
  if (!o.sigma || o.calibrated) return {};
  const std::string s = defaultGainSentence(d, o.model);
  if (s.empty()) return {};
  return s + ": the bound holds for no real board. Set simulation.gain (glint gap fits it per position: pairs.csv's gain_" +
         (o.model == localizer::ForwardModel::Sum ? "sum" : "product") +
         " column) or bound a calibrated model (--model MODEL.json, glint calibrate)";
}

CrlbResult crlbOver(const localizer::Array& a, const std::vector<Vec3>& positions, const CrlbOptions& o) {
  CrlbResult r;
  r.positions = positions;
  const ArrayPlane plane(a);
  for (const Vec3& p : positions) {
    if (plane.onOrBehind(p)) {
      localizer::Crlb none;
      none.gdop = std::nan("");
      none.note = "on or below the sensors' plane, where no object can be";
      r.bounds.push_back(std::move(none));
      continue;
    }
    const localizer::SigmaOfReading sigma = o.sigma ? o.sigma : [&](std::size_t, double P) { return o.noise.sigma(P); };
    r.bounds.push_back(o.calibrated ? localizer::cramerRaoCalibrated(*o.calibrated, a, p, sigma, o.gainUnknown)
                       : o.sigma    ? localizer::cramerRao(a, p, o.model, o.gain, o.sigma, o.gainUnknown)
                                    : localizer::cramerRao(a, p, o.model, o.gain, o.noise, o.gainUnknown));
  }
  return r;
}

std::string crlbCsv(const CrlbResult& r) {
  std::ostringstream text;
  text << "position,x,y,z,crlb_xx,crlb_xy,crlb_xz,crlb_yy,crlb_yz,crlb_zz,sqrt_trace,gdop,note\n";
  for (std::size_t i = 0; i < r.positions.size(); ++i) {
    const Vec3& p = r.positions[i];
    const localizer::Crlb& c = r.bounds[i];
    text << i << "," << num(p.x()) << "," << num(p.y()) << "," << num(p.z());
    if (c.ok)
      text << "," << num(c.cov(0, 0)) << "," << num(c.cov(0, 1)) << "," << num(c.cov(0, 2)) << "," << num(c.cov(1, 1)) << ","
           << num(c.cov(1, 2)) << "," << num(c.cov(2, 2)) << "," << num(c.sqrtTrace);
    else
      text << ",,,,,,,";
    text << "," << (std::isfinite(c.gdop) ? num(c.gdop) : std::string()) << "," << csvField(c.note) << "\n";
  }
  return text.str();
}

std::vector<std::string> inPlaneWarnings(const localizer::Array& a, const LocalizeResult& r) {
  const ArrayPlane plane(a);
  std::vector<std::string> out;
  for (std::size_t k = 0; k < r.methods.size(); ++k) {
    std::size_t ok = 0, in = 0;
    for (std::size_t i = 0; i < r.positions.size(); ++i)
      if (const auto& e = r.at(i, k); e.status == localizer::Status::Ok) ++ok, in += plane.holds(e.position);
    if (in) out.push_back(inPlaneSentence(r.methods[k], in, ok));
  }
  return out;
}

std::vector<std::string> fitWarnings(const LocalizeResult& r) {
  std::vector<std::string> out;
  for (std::size_t k = 0; k < r.methods.size(); ++k) {
    std::size_t tested = 0, misfit = 0;
    for (std::size_t i = 0; i < r.positions.size(); ++i)
      if (const auto& e = r.at(i, k); e.status == localizer::Status::Ok && std::isfinite(e.fitP)) ++tested, misfit += e.fitP < kMisfitP;
    if (misfit == 0 || !(double(misfit) > 10 * kMisfitP * double(tested))) continue;
    out.push_back(r.methods[k] + ": " + std::to_string(misfit) + " of its " + std::to_string(tested) +
                  " estimates fit their readings worse than the standard errors allow (chi-square p < 0.001 over the readings less "
                  "the unknowns; chance gives 0.1 %): the model assumed does not describe these readings within their errors");
  }
  return out;
}

std::vector<std::string> localizeWarnings(const localizer::Array& a, const localizer::CalibratedModel* cal, const LocalizeResult& r,
                                          bool fitTest) {
  std::vector<std::string> out = inPlaneWarnings(a, r);
  if (fitTest)
    for (std::string& w : fitWarnings(r)) out.push_back(std::move(w));
  for (std::size_t k = 0; cal && k < r.methods.size(); ++k) {
    if (r.methods[k] != kCalibratedMethod) continue;
    std::size_t ok = 0, onFace = 0;
    for (std::size_t i = 0; i < r.positions.size(); ++i)
      if (const auto& e = r.at(i, k); e.status == localizer::Status::Ok) ++ok, onFace += cal->onFace(e.position);
    if (onFace) out.push_back(boxFaceSentence(r.methods[k], cal->lo, cal->hi, onFace, ok));
  }
  return out;
}

std::vector<std::string> statusNotes(const LocalizeResult& r, std::size_t perMethod) {
  std::vector<std::string> out;
  const std::size_t np = r.positions.size();
  for (std::size_t k = 0; k < r.methods.size(); ++k) {
    struct Group {
      localizer::Status status;
      const std::string* note;
      std::vector<std::size_t> at;  // the first few position indices
      std::size_t count = 0;
    };
    std::vector<Group> groups;
    std::unordered_map<std::string, std::size_t> index;  // status and note -> group (notes may name numbers)
    for (std::size_t i = 0; i < np; ++i) {
      const localizer::Estimate& e = r.at(i, k);
      if (e.status == localizer::Status::Ok) continue;
      const auto [it, added] = index.try_emplace(std::string(localizer::statusName(e.status)) + '\n' + e.note, groups.size());
      if (added) groups.push_back(Group{e.status, &e.note, {}, 0});
      Group& g = groups[it->second];
      if (g.at.size() < 3) g.at.push_back(r.positions[i]);
      ++g.count;
    }
    std::stable_sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) { return a.count > b.count; });
    for (std::size_t gi = 0; gi < groups.size(); ++gi) {
      const Group& g = groups[gi];
      if (gi == perMethod) {
        std::size_t rest = 0;
        for (std::size_t j = gi; j < groups.size(); ++j) rest += groups[j].count;
        const std::size_t reasons = groups.size() - gi;
        out.push_back(r.methods[k] + ": " + std::to_string(rest) + (rest == 1 ? " more estimate" : " more estimates") + " not ok, for " +
                      std::to_string(reasons) + (reasons == 1 ? " other reason" : " other reasons"));
        break;
      }
      std::string at = g.count == 1 ? " (position " : " (positions ";
      for (std::size_t j = 0; j < g.at.size(); ++j) at += (j ? ", " : "") + std::to_string(g.at[j]);
      at += g.count > g.at.size() ? ", ...)" : ")";
      out.push_back(r.methods[k] + ": " + std::to_string(g.count) + " of " + std::to_string(np) + " estimates " +
                    localizer::statusName(g.status) + at + (g.note->empty() ? std::string() : ": " + *g.note));
    }
  }
  return out;
}

}  // namespace glint::studies
