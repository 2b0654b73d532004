// glint gap SCENE [--out DIR] [--methods M,...] [--models sum,product] [--calibrated MODEL]
// The gap study (issue 5, docs/gap.md): every localiser, under each assumed model, on the
// ideal-model powers (the control), the ray-traced powers and, with [noise], the noisy
// readings, over the scene's gap sweep ([gap], else [positions]).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "npy.h"
#include "parallel.h"
#include "study.h"
#include "glint/localizer/calibrated.h"
#include "glint/localizer/methods.h"
#include "glint/optics/error.h"
#include "glint/raytrace/sweep.h"
#include "glint/scenes/build.h"
#include "glint/scenes/surface.h"

namespace glint::app {

namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.15g", v);
  return b;
}

// Order statistics of a sample; percentiles by linear interpolation between order statistics
// (numpy's default).
struct Stats {
  std::size_t n = 0;
  double mean = NAN, median = NAN, rms = NAN, p95 = NAN, max = NAN;
};
double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double h = (double(v.size()) - 1) * q;
  const auto lo = std::size_t(std::floor(h));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (h - double(lo)) * (v[hi] - v[lo]);
}
Stats statsOf(const std::vector<double>& v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0, s2 = 0, mx = 0;
  for (double x : v) sum += x, s2 += x * x, mx = std::max(mx, x);
  s.mean = sum / double(v.size());
  s.rms = std::sqrt(s2 / double(v.size()));
  s.max = mx;
  s.median = percentile(v, 0.5);
  s.p95 = percentile(v, 0.95);
  return s;
}
nlohmann::ordered_json statsJson(const Stats& s) {
  auto j = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
  return {{"mean", j(s.mean)}, {"median", j(s.median)}, {"rms", j(s.rms)}, {"p95", j(s.p95)}, {"max", j(s.max)}};
}

struct Row {
  localizer::Estimate est;
  bool supported = true;
  Vec3 err = Vec3::Constant(NAN), surf = Vec3::Constant(NAN), glint = Vec3::Constant(NAN);
  double glintNearest = NAN;
};

}  // namespace

Action addGap(CLI::App& app) {
  auto* cmd = app.add_subcommand("gap", "The gap study: ideal model vs ray-traced physics, per method and model");
  struct Opts {
    SceneArgs scene;
    std::string out = "gap", calibrated;
    std::vector<std::string> methods{"all"}, models{"sum", "product"};
    int threads = 0;
    bool quiet = false, resume = false;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--out", o->out, "Output folder")->capture_default_str();
  cmd->add_option("--methods", o->methods, "Comma list of spheroid, sphere, hanebeck, trilateration, selig, ml; or all")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--models", o->models, "Assumed forward models: sum (000 eq. 1), product (eq. 2)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--calibrated", o->calibrated, "Also run the calibrated localiser of this model file (glint calibrate)");
  cmd->add_option("--threads", o->threads, "Threads (0: all); the output does not depend on it")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--quiet", o->quiet, "No progress bar");
  cmd->add_flag("--resume", o->resume, "Continue a killed study from DIR/gap.journal (the traced blocks are kept)");
  return [o]() {
    namespace fs = std::filesystem;
    const scenes::SceneDesc d = o->scene.load();
    const scenes::ObjectGeometry geom = scenes::buildObject(d, 0);
    printWarnings(geom.warnings);
    // Methods and models.
    const std::vector<localizer::Method> methods = chooseMethods("--methods", o->methods);
    std::vector<std::string> models;
    for (const auto& m : o->models) {
      if (m != "sum" && m != "product") throw InputError("--models: unknown model \"" + m + "\" (expected sum, product)");
      if (std::find(models.begin(), models.end(), m) == models.end()) models.push_back(m);
    }
    if (models.empty()) throw InputError("--models: no model given");
    const localizer::Array array = arrayOf(d);
    std::optional<localizer::CalibratedModel> cal;
    if (!o->calibrated.empty()) cal = loadModelFor(o->calibrated, array);
    std::error_code ec;
    fs::create_directories(o->out, ec);
    if (ec) throw InputError("--out " + o->out + ": cannot create folder (" + ec.message() + ")");

    const scenes::PositionSet& sweep = d.gapSweep();
    const std::size_t np = sweep.size(), n = d.sensors.size(), pairs = n * n;
    const auto t0 = std::chrono::steady_clock::now();
    SweepJournal journal;
    journal.path = (fs::path(o->out) / "gap.journal").string();
    journal.resume = o->resume;
    journal.fingerprint = "gap " + sha256File(d.path) + " overrides";
    for (const auto& ov : d.overrides) journal.fingerprint += " " + ov;
    journal.fingerprint += " seed " + std::to_string(d.simulation.seed) + " bounces " + std::to_string(d.simulation.maxBounces) +
                           " glint " + glintVersion();
    const SweepPowers rt = traceSweep(d, sweep, 0, d.simulation.samples, o->threads, o->quiet ? ProgressFn{} : progressBar(), &journal);
    const double traceSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!isRoot()) return kExitOk;  // MPI: the other ranks only traced

    std::vector<std::string> inputs{"ideal", "raytrace"};
    if (d.noise) inputs.push_back("noisy");
    std::vector<std::string> modelAxis = models;
    if (cal) modelAxis.push_back("calibrated");
    const std::size_t nI = inputs.size(), nM = modelAxis.size(), nK = methods.size();
    auto slot = [&](std::size_t i, std::size_t in, std::size_t mo, std::size_t me) { return ((i * nI + in) * nM + mo) * nK + me; };
    std::vector<Row> rows(np * nI * nM * nK);
    std::vector<char> present(rows.size(), 0);
    std::vector<Vec3> glintMean(np);

    // Held-out check: gap positions that are calibration nodes.
    std::size_t atNodes = 0;
    if (cal && cal->form == localizer::CalibratedModel::Form::Table) {
      for (std::size_t i = 0; i < np; ++i) {
        const Vec3 p = sweep.at(i);
        bool node = true;
        for (int ax = 0; ax < 3 && node; ++ax) {
          const int s = cal->steps[std::size_t(ax)];
          if (s == 1) { node = std::abs(p[ax] - cal->lo[ax]) < 1e-9; continue; }
          const double u = (p[ax] - cal->lo[ax]) / (cal->hi[ax] - cal->lo[ax]) * (s - 1);
          node = std::abs(u - std::round(u)) < 1e-6 && u > -1e-6 && u < s - 1 + 1e-6;
        }
        atNodes += node;
      }
      if (atNodes > 0)
        std::cerr << "warning: " << atNodes << " of the " << np << " gap positions are nodes of the calibration grid: they are not held out\n";
    }

    tbb::task_arena arena(o->threads > 0 ? o->threads : tbb::task_arena::automatic);
    arena.execute([&] {
      tbb::parallel_for(std::size_t(0), np, [&](std::size_t i) {
        const Vec3 p = sweep.at(i);
        const scenes::SurfaceQuery sq(geom, p);
        std::vector<Vec3> gl(pairs);
        Vec3 gm = Vec3::Zero();
        for (std::size_t k = 0; k < pairs; ++k) {
          gl[k] = sq.glintPoint(array.emitters[k / n], array.receivers[k % n]);
          gm += gl[k];
        }
        gm /= double(pairs);
        glintMean[i] = gm;
        for (std::size_t in = 0; in < nI; ++in)
          for (std::size_t mo = 0; mo < nM; ++mo) {
            const std::string& model = modelAxis[mo];
            if (model == "calibrated" && inputs[in] == "ideal") continue;
            localizer::Measurements m(n);
            m.truth = p;
            for (std::size_t k = 0; k < pairs; ++k) {
              const auto e = Eigen::Index(k / n), r = Eigen::Index(k % n);
              double P = 0, s = 0;
              if (inputs[in] == "ideal") {
                P = raytrace::idealPower(d, model == "product" ? scenes::SimulationModel::IdealProduct : scenes::SimulationModel::IdealSum, p,
                                         k / n, k % n);
              } else {
                P = rt.power(Eigen::Index(i), Eigen::Index(k));
                s = rt.stderr_(Eigen::Index(i), Eigen::Index(k));
                if (inputs[in] == "noisy") P = raytrace::noisyReading(d, i, k / n, k % n, P);
              }
              m.power(e, r) = (P > 0 && std::isfinite(P)) ? P : std::nan("");
              m.stderr_(e, r) = s;
            }
            localizer::Options opt;
            opt.model = model == "product" ? localizer::ForwardModel::Product : localizer::ForwardModel::Sum;
            for (std::size_t me = 0; me < nK; ++me) {
              Row& row = rows[slot(i, in, mo, me)];
              const bool closedForm = methods[me].name != "ml";
              if (model == "calibrated" && methods[me].name != "ml") continue;
              present[slot(i, in, mo, me)] = 1;
              if (model == "product" && closedForm) {
                row.supported = false;
                row.est = localizer::Estimate::fail(localizer::Status::Failed, "the closed forms assume the sum model");
                continue;
              }
              row.est = model == "calibrated" ? localizer::locateCalibrated(*cal, array, m, opt) : methods[me].run(array, m, opt);
              if (row.est.status != localizer::Status::Ok) continue;
              const Vec3 x = row.est.position;
              row.err = x - p;
              row.surf = x - sq.closestPoint(x);
              row.glint = x - gm;
              double best = INFINITY;
              for (const Vec3& g : gl) best = std::min(best, (x - g).norm());
              row.glintNearest = best;
            }
          }
      });
    });

    // gap.csv and gap.npy.
    std::ostringstream csv;
    csv << "position,input,model,method,status,x,y,z,scale,residual,true_x,true_y,true_z,error_x,error_y,error_z,error,"
           "surface_dx,surface_dy,surface_dz,surface_error,glint_dx,glint_dy,glint_dz,glint_error,glint_nearest_error\n";
    constexpr std::size_t kFields = 12;
    std::vector<double> npy(rows.size() * kFields, NAN);
    for (std::size_t i = 0; i < np; ++i) {
      const Vec3 p = sweep.at(i);
      for (std::size_t in = 0; in < nI; ++in)
        for (std::size_t mo = 0; mo < nM; ++mo)
          for (std::size_t me = 0; me < nK; ++me) {
            const std::size_t s = slot(i, in, mo, me);
            if (!present[s]) continue;
            const Row& r = rows[s];
            const bool ok = r.est.status == localizer::Status::Ok;
            csv << i << "," << inputs[in] << "," << modelAxis[mo] << "," << methods[me].name << ","
                << (r.supported ? localizer::statusName(r.est.status) : "unsupported") << ",";
            if (ok) {
              const Vec3& x = r.est.position;
              csv << num(x.x()) << "," << num(x.y()) << "," << num(x.z()) << "," << num(r.est.scale) << "," << num(r.est.residual) << ",";
            } else {
              csv << ",,,,,";
            }
            csv << num(p.x()) << "," << num(p.y()) << "," << num(p.z()) << ",";
            if (ok) {
              csv << num(r.err.x()) << "," << num(r.err.y()) << "," << num(r.err.z()) << "," << num(r.err.norm()) << ","
                  << num(r.surf.x()) << "," << num(r.surf.y()) << "," << num(r.surf.z()) << "," << num(r.surf.norm()) << ","
                  << num(r.glint.x()) << "," << num(r.glint.y()) << "," << num(r.glint.z()) << "," << num(r.glint.norm()) << ","
                  << num(r.glintNearest) << "\n";
            } else {
              csv << ",,,,,,,,,,,,\n";
            }
            double* f = &npy[s * kFields];
            f[0] = ok ? 1.0 : 0.0;
            if (ok) {
              const double v[] = {r.est.position.x(), r.est.position.y(), r.est.position.z(), r.err.x(), r.err.y(), r.err.z(),
                                  r.err.norm(), r.surf.norm(), r.glint.norm(), r.glintNearest, r.est.scale};
              for (std::size_t q = 0; q < 11; ++q) f[q + 1] = v[q];
            }
          }
    }

    // pairs.csv: the intensity-space gap, and the effective range-sum exponent of each pair:
    // ln P = a_k - k ln s by least squares over the positions where the pair sees light; the
    // global exponent is the common slope with one intercept per pair. Both from the pairs'
    // centred sums, collected once.
    std::vector<double> exponent(pairs, NAN);
    double globalExponent = NAN;
    {
      double gxy = 0, gxx = 0;
      for (std::size_t k = 0; k < pairs; ++k) {
        std::vector<std::pair<double, double>> v;
        for (std::size_t i = 0; i < np; ++i) {
          const double P = rt.power(Eigen::Index(i), Eigen::Index(k));
          if (!(P > 0)) continue;
          const Vec3 p = sweep.at(i);
          v.push_back({std::log((p - array.emitters[k / n]).norm() + (p - array.receivers[k % n]).norm()), std::log(P)});
        }
        if (v.size() < 2) continue;
        double mx = 0, my = 0, raw = 0;
        for (auto& [x, y] : v) mx += x, my += y, raw += x * x;
        mx /= double(v.size()), my /= double(v.size());
        double sxy = 0, sxx = 0;
        for (auto& [x, y] : v) sxy += (x - mx) * (y - my), sxx += (x - mx) * (x - mx);
        if (sxx > 1e-12 * raw) exponent[k] = -sxy / sxx;
        gxy += sxy, gxx += sxx;
      }
      if (gxx > 0) globalExponent = -gxy / gxx;
    }
    std::ostringstream pc;
    pc << "position,x,y,z,emitter,receiver,range_sum_m,raytrace,stderr";
    for (const auto& m : models) pc << ",ideal_" << m << ",gain_" << m << ",ratio_" << m;
    pc << ",exponent\n";
    std::vector<double> lnRatio[2];
    for (std::size_t i = 0; i < np; ++i) {
      const Vec3 p = sweep.at(i);
      std::vector<double> gains;
      for (const auto& m : models) {
        const auto sm = m == "product" ? scenes::SimulationModel::IdealProduct : scenes::SimulationModel::IdealSum;
        gains.push_back(bestCommonGain(d, sm, p, [&](std::size_t e, std::size_t r) {
          return rt.power(Eigen::Index(i), Eigen::Index(e * n + r));
        }));
      }
      for (std::size_t k = 0; k < pairs; ++k) {
        const double P = rt.power(Eigen::Index(i), Eigen::Index(k));
        const double rs = (p - array.emitters[k / n]).norm() + (p - array.receivers[k % n]).norm();
        pc << i << "," << num(p.x()) << "," << num(p.y()) << "," << num(p.z()) << "," << array.names[k / n] << ","
           << array.names[k % n] << "," << num(rs) << "," << num(P) << "," << num(rt.stderr_(Eigen::Index(i), Eigen::Index(k)));
        for (std::size_t mi = 0; mi < models.size(); ++mi) {
          const auto sm = models[mi] == "product" ? scenes::SimulationModel::IdealProduct : scenes::SimulationModel::IdealSum;
          const double ideal = raytrace::idealPower(d, sm, p, k / n, k % n);
          const double ratio = P / (gains[mi] * ideal);
          pc << "," << num(ideal) << "," << num(gains[mi]) << "," << num(ratio);
          if (P > 0) lnRatio[models[mi] == "product"].push_back(std::abs(std::log(ratio)));
        }
        pc << "," << num(exponent[k]) << "\n";
      }
    }

    // summary.json and summary.md.
    nlohmann::ordered_json js;
    js["scene"] = d.path;
    js["scene_sha256"] = sha256File(d.path);
    js["overrides"] = d.overrides;
    js["glint_version"] = glintVersion();
    js["seed"] = d.simulation.seed;
    js["samples"] = d.simulation.samples;
    js["max_bounces"] = d.simulation.maxBounces;
    js["object"] = std::string(scenes::shapeName(d.object.shape)) + ", " + scenes::materialName(d.material.model);
    js["positions"] = np;
    js["layout_diameter_m"] = array.diameter();
    js["inputs"] = inputs;
    js["models"] = modelAxis;
    if (cal) {
      js["calibrated_model"] = {{"file", o->calibrated},
                                {"form", cal->form == localizer::CalibratedModel::Form::Table ? "table" : "parametric"},
                                {"provenance", cal->provenance},
                                {"gap_positions_at_calibration_nodes", atNodes}};
    }
    js["reference_points"] = "error: against the object's reference point; surface_error: against the surface point nearest "
                             "the estimate; glint_error: against the mean of the pairs' glint points (the surface points "
                             "of least range sum); glint_nearest_error: against the nearest pair's glint point";
    struct Entry {
      std::string input, model, method;
      std::size_t ok = 0;
      Stats err, surf, glint, nearest;
      Vec3 bias = Vec3::Zero();
    };
    std::vector<Entry> entries;
    for (std::size_t in = 0; in < nI; ++in)
      for (std::size_t mo = 0; mo < nM; ++mo)
        for (std::size_t me = 0; me < nK; ++me) {
          if (!present[slot(0, in, mo, me)] || !rows[slot(0, in, mo, me)].supported) continue;
          Entry e;
          e.input = inputs[in], e.model = modelAxis[mo], e.method = methods[me].name;
          std::vector<double> a, b, c, g;
          for (std::size_t i = 0; i < np; ++i) {
            const Row& r = rows[slot(i, in, mo, me)];
            if (r.est.status != localizer::Status::Ok) continue;
            ++e.ok;
            a.push_back(r.err.norm()), b.push_back(r.surf.norm()), c.push_back(r.glint.norm()), g.push_back(r.glintNearest);
            e.bias += r.err;
          }
          if (e.ok) e.bias /= double(e.ok);
          else e.bias = Vec3::Constant(NAN);
          e.err = statsOf(a), e.surf = statsOf(b), e.glint = statsOf(c), e.nearest = statsOf(g);
          entries.push_back(e);
        }
    auto closest = [](const Entry& e) -> std::string {
      if (!e.ok) return "";
      const double v[] = {e.err.median, e.surf.median, e.glint.median};
      const char* names[] = {"centre", "surface", "glint"};
      return names[std::min_element(v, v + 3) - v];
    };
    js["entries"] = nlohmann::ordered_json::array();
    for (const auto& e : entries) {
      auto b = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
      js["entries"].push_back({{"input", e.input},
                               {"model", e.model},
                               {"method", e.method},
                               {"positions", np},
                               {"ok_fraction", double(e.ok) / double(np)},
                               {"error_m", statsJson(e.err)},
                               {"bias_m", {b(e.bias.x()), b(e.bias.y()), b(e.bias.z())}},
                               {"surface_error_m", statsJson(e.surf)},
                               {"glint_error_m", statsJson(e.glint)},
                               {"glint_nearest_error_m", statsJson(e.nearest)},
                               {"closest_reference", closest(e)}});
    }
    // The best ideal-model method on the ray-traced input, and the calibrated one beside it.
    const Entry* bestIdeal = nullptr;
    const Entry* calibrated = nullptr;
    for (const auto& e : entries) {
      if (e.input != "raytrace" || e.ok == 0) continue;
      if (e.model == "calibrated") calibrated = &e;
      else if (double(e.ok) >= 0.9 * double(np) && (!bestIdeal || e.err.rms < bestIdeal->err.rms)) bestIdeal = &e;
    }
    if (bestIdeal) js["best_ideal_raytrace"] = {{"model", bestIdeal->model}, {"method", bestIdeal->method}, {"rms_m", bestIdeal->err.rms}};
    if (calibrated) {
      js["calibrated_raytrace"] = {{"rms_m", calibrated->err.rms}, {"ok_fraction", double(calibrated->ok) / double(np)}};
      if (bestIdeal) js["calibrated_improvement"] = bestIdeal->err.rms / calibrated->err.rms;
    }
    nlohmann::ordered_json pj = nlohmann::ordered_json::array();
    for (std::size_t k = 0; k < pairs; ++k)
      pj.push_back({{"emitter", array.names[k / n]}, {"receiver", array.names[k % n]},
                    {"exponent", std::isfinite(exponent[k]) ? nlohmann::ordered_json(exponent[k]) : nlohmann::ordered_json(nullptr)}});
    js["range_sum_exponent"] = {{"global", std::isfinite(globalExponent) ? nlohmann::ordered_json(globalExponent) : nlohmann::ordered_json(nullptr)},
                                {"ideal", 2.0},
                                {"pairs", pj}};
    nlohmann::ordered_json ig;
    for (std::size_t mi = 0; mi < models.size(); ++mi) {
      const Stats s = statsOf(lnRatio[models[mi] == "product"]);
      ig[models[mi]] = {{"abs_ln_ratio", statsJson(s)}};
    }
    js["intensity_gap"] = ig;
    js["npy"] = {{"file", "gap.npy"},
                 {"shape", {np, nI, nM, nK, kFields}},
                 {"axes", {"position", "input", "model", "method", "field"}},
                 {"inputs", inputs},
                 {"models", modelAxis},
                 {"methods", [&] { std::vector<std::string> v; for (auto& m : methods) v.push_back(m.name); return v; }()},
                 {"fields", {"ok", "x", "y", "z", "error_x", "error_y", "error_z", "error", "surface_error", "glint_error",
                             "glint_nearest_error", "scale"}},
                 {"missing", "NaN (not run, unsupported or not ok)"}};

    std::ostringstream md;
    md << "# Gap study: " << d.path << "\n\n";
    md << np << " positions, " << scenes::shapeName(d.object.shape) << " (" << scenes::materialName(d.material.model)
       << "), " << d.simulation.samples << " samples per emitter, seed " << d.simulation.seed << ". Errors in mm; "
       << "`vs surface` and `vs glint` measure the estimate against the nearest surface point and the mean glint point.\n\n";
    md << "| input | model | method | ok | RMS | median | p95 | max | RMS vs surface | RMS vs glint | closest to |\n";
    md << "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n";
    auto mm = [](double v) {
      if (!std::isfinite(v)) return std::string("-");
      char b[32];
      std::snprintf(b, sizeof b, v * 1e3 < 0.01 ? "%.2e" : "%.3g", v * 1e3);
      return std::string(b);
    };
    for (const auto& e : entries) {
      char okp[16];
      std::snprintf(okp, sizeof okp, "%.0f%%", 100.0 * double(e.ok) / double(np));
      md << "| " << e.input << " | " << e.model << " | " << e.method << " | " << okp << " | " << mm(e.err.rms) << " | "
         << mm(e.err.median) << " | " << mm(e.err.p95) << " | " << mm(e.err.max) << " | " << mm(e.surf.rms) << " | "
         << mm(e.glint.rms) << " | " << closest(e) << " |\n";
    }
    md << "\n";
    if (std::isfinite(globalExponent))
      md << "Range-sum law fitted to the ray-traced powers: P ~ s^-" << num(std::round(globalExponent * 1000) / 1000)
         << " (the ideal model has 2).";
    for (std::size_t mi = 0; mi < models.size(); ++mi) {
      const Stats s = statsOf(lnRatio[models[mi] == "product"]);
      if (s.n) md << " Intensity gap to the " << models[mi] << " model after each position's best gain: median |ln ratio| "
                  << num(std::round(s.median * 1000) / 1000) << ", max " << num(std::round(s.max * 1000) / 1000) << ".";
    }
    md << "\n";
    if (bestIdeal) md << "\nBest ideal-model method on the ray-traced input: " << bestIdeal->method << " (" << bestIdeal->model
                      << "), RMS " << mm(bestIdeal->err.rms) << " mm.";
    if (calibrated)
      md << " Calibrated localiser: RMS " << mm(calibrated->err.rms) << " mm"
         << (bestIdeal ? " (" + num(std::round(bestIdeal->err.rms / calibrated->err.rms * 10) / 10) + "x lower)" : std::string()) << ".";
    md << "\n";

    const fs::path dir(o->out);
    const std::string c = csv.str(), p = pc.str(), s = js.dump(2) + "\n", m = md.str();
    writeFileAtomically((dir / "gap.csv").string(), [&](std::FILE* f) { std::fputs(c.c_str(), f); });
    writeFileAtomically((dir / "gap.npy").string(),
                        [&](std::FILE* f) { writeNpy(f, {np, nI, nM, nK, kFields}, npy.data()); });
    writeFileAtomically((dir / "pairs.csv").string(), [&](std::FILE* f) { std::fputs(p.c_str(), f); });
    writeFileAtomically((dir / "summary.json").string(), [&](std::FILE* f) { std::fputs(s.c_str(), f); });
    writeFileAtomically((dir / "summary.md").string(), [&](std::FILE* f) { std::fputs(m.c_str(), f); });
    fs::remove(journal.path);  // every output is in place
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "gap: " << np << " positions x " << nI << " inputs x " << nM << " models x " << nK << " methods -> "
              << (dir / "summary.md").string() << " (" << traceSeconds << " s tracing, " << total << " s in all)\n";
    return kExitOk;
  };
}

}  // namespace glint::app
