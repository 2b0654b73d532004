// The gap study's files (docs/gap.md): writers, and the reader used by `glint plot gap DIR`
// and the report's reuse of an earlier study.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "glint/optics/error.h"
#include "glint/raytrace/sweep.h"
#include "glint/studies/files.h"
#include "glint/studies/gap.h"

namespace glint::studies {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

Json orNull(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json statsJson(const GapStats& s) {
  return {{"mean", orNull(s.mean)}, {"median", orNull(s.median)}, {"rms", orNull(s.rms)}, {"p95", orNull(s.p95)}, {"max", orNull(s.max)}};
}

std::vector<std::string> names(const std::vector<GapInput>& v) {
  std::vector<std::string> out;
  for (auto i : v) out.push_back(gapInputName(i));
  return out;
}
std::vector<std::string> names(const std::vector<AssumedModel>& v) {
  std::vector<std::string> out;
  for (const auto& m : v) out.push_back(m.name());
  return out;
}

std::string mm(double v) { return formatMillimetres(v); }

}  // namespace

std::string formatMillimetres(double v) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, v * 1e3 < 0.01 ? "%.2e" : "%.3g", v * 1e3);
  return b;
}

const std::vector<std::string>& gapNpyFields() {
  static const std::vector<std::string> f = {"ok",          "x",     "y",           "z",           "error_x", "error_y",
                                             "error_z",     "error", "surface_error", "glint_error", "glint_nearest_error", "scale"};
  return f;
}

namespace {

const char* kGapCsvHeader =
    "position,input,model,method,status,x,y,z,scale,residual,true_x,true_y,true_z,error_x,error_y,error_z,error,"
    "surface_dx,surface_dy,surface_dz,surface_error,glint_dx,glint_dy,glint_dz,glint_error,glint_nearest_error\n";

// gap.csv's rows of positions first .. first + count - 1 (rows ordered as GapResult::row).
std::string gapCsvRows(const GapResult& r, const std::vector<GapRow>& rows, std::size_t first, std::size_t count) {
  std::ostringstream csv;
  const std::size_t nI = r.inputs.size(), nM = r.models.size(), nK = r.methods.size();
  for (std::size_t i = first; i < first + count; ++i) {
    const Vec3 p = r.positions[i];
    for (std::size_t in = 0; in < nI; ++in)
      for (std::size_t mo = 0; mo < nM; ++mo)
        for (std::size_t me = 0; me < nK; ++me) {
          const GapRow& row = rows[(((i - first) * nI + in) * nM + mo) * nK + me];
          if (!row.present) continue;
          const bool ok = row.est.status == localizer::Status::Ok;
          csv << i << "," << gapInputName(r.inputs[in]) << "," << r.models[mo].name() << "," << r.methods[me] << ","
              << localizer::statusName(row.est.status) << ",";
          if (ok) {
            const Vec3& x = row.est.position;
            csv << num(x.x()) << "," << num(x.y()) << "," << num(x.z()) << "," << num(row.est.scale) << "," << num(row.est.residual) << ",";
          } else {
            csv << ",,,,,";
          }
          csv << num(p.x()) << "," << num(p.y()) << "," << num(p.z()) << ",";
          if (ok) {
            csv << num(row.err.x()) << "," << num(row.err.y()) << "," << num(row.err.z()) << "," << num(row.err.norm()) << ","
                << num(row.surf.x()) << "," << num(row.surf.y()) << "," << num(row.surf.z()) << "," << num(row.surf.norm()) << ","
                << num(row.glint.x()) << "," << num(row.glint.y()) << "," << num(row.glint.z()) << "," << num(row.glint.norm()) << ","
                << num(row.glintNearest) << "\n";
          } else {
            csv << ",,,,,,,,,,,,\n";
          }
        }
  }
  return csv.str();
}

std::vector<std::size_t> npyShape(const GapResult& r) {
  return {r.positions.size(), r.inputs.size(), r.models.size(), r.methods.size(), gapNpyFields().size()};
}

// gap.npy's float64 values of `rows` (without the header).
std::string gapNpyRows(const std::vector<GapRow>& rows) {
  const std::size_t kFields = gapNpyFields().size();
  std::vector<double> npy(rows.size() * kFields, NAN);
  for (std::size_t s = 0; s < rows.size(); ++s) {
    const GapRow& row = rows[s];
    if (!row.present) continue;
    const bool ok = row.est.status == localizer::Status::Ok;
    double* f = &npy[s * kFields];
    f[0] = ok ? 1.0 : 0.0;
    if (!ok) continue;
    const double v[] = {row.est.position.x(), row.est.position.y(), row.est.position.z(), row.err.x(), row.err.y(), row.err.z(),
                        row.err.norm(), row.surf.norm(), row.glint.norm(), row.glintNearest, row.est.scale};
    for (std::size_t q = 0; q < 11; ++q) f[q + 1] = v[q];
  }
  return std::string(reinterpret_cast<const char*>(npy.data()), npy.size() * sizeof(double));
}

}  // namespace

std::string gapCsv(const GapResult& r) { return kGapCsvHeader + gapCsvRows(r, r.rows, 0, r.positions.size()); }

std::string gapNpy(const GapResult& r) { return npyHeader(npyShape(r), "<f8") + gapNpyRows(r.rows); }

GapPairs gapPairsOf(const scenes::SceneDesc& d, const GapResult& r) {
  const std::size_t n = r.sensors.size(), pairs = n * n;
  GapPairs g;
  for (std::size_t mi = 0; mi < r.idealModels; ++mi) g.models.push_back(r.models[mi].name());
  for (std::size_t i = 0; i < r.positions.size(); ++i) {
    const Vec3 p = r.positions[i];
    for (std::size_t k = 0; k < pairs; ++k) {
      if (!d.measured(k / n, k % n)) continue;  // a pair the electronics do not measure has no row
      GapPairs::Row row;
      row.position = i, row.truth = p;
      row.emitter = r.sensors[k / n], row.receiver = r.sensors[k % n];
      const Vec3 e = d.sensors[k / n].emitterPosition(), rc = d.sensors[k % n].receiverPosition();
      row.rangeSum = (p - e).norm() + (p - rc).norm();
      row.power = r.power(Eigen::Index(i), Eigen::Index(k));
      row.stderr_ = r.stderr_(Eigen::Index(i), Eigen::Index(k));
      for (std::size_t mi = 0; mi < r.idealModels; ++mi) {
        const double ideal = raytrace::idealPower(d, r.models[mi].ideal, p, k / n, k % n);
        row.ideal.push_back(ideal), row.gain.push_back(r.gains[i][mi]), row.ratio.push_back(row.power / (r.gains[i][mi] * ideal));
      }
      row.exponent = r.exponent[k];
      g.rows.push_back(std::move(row));
    }
  }
  return g;
}

std::string pairsCsv(const scenes::SceneDesc& d, const GapResult& r) {
  const GapPairs g = gapPairsOf(d, r);
  std::ostringstream pc;
  pc << "position,x,y,z,emitter,receiver,range_sum_m,raytrace,stderr";
  for (const auto& m : g.models) pc << ",ideal_" << m << ",gain_" << m << ",ratio_" << m;
  pc << ",exponent\n";
  for (const auto& row : g.rows) {
    const Vec3& p = row.truth;
    pc << row.position << "," << num(p.x()) << "," << num(p.y()) << "," << num(p.z()) << "," << row.emitter << "," << row.receiver << ","
       << num(row.rangeSum) << "," << num(row.power) << "," << num(row.stderr_);
    for (std::size_t mi = 0; mi < g.models.size(); ++mi) pc << "," << num(row.ideal[mi]) << "," << num(row.gain[mi]) << "," << num(row.ratio[mi]);
    pc << "," << num(row.exponent) << "\n";
  }
  return pc.str();
}

namespace {

// {"ok": n, "unidentifiable": n, ...}: the positions of each status that occurred.
Json statusCounts(const GapEntry& e) {
  Json j = Json::object();
  for (std::size_t k = 0; k < e.statuses.size(); ++k)
    if (e.statuses[k]) j[localizer::statusName(localizer::kStatuses[k])] = e.statuses[k];
  return j;
}

// The most frequent status of an entry ("-" when none was counted).
std::string dominantStatus(const GapEntry& e) {
  std::size_t best = 0, k = e.statuses.size();
  for (std::size_t i = 0; i < e.statuses.size(); ++i)
    if (e.statuses[i] > best) best = e.statuses[i], k = i;
  return k < e.statuses.size() ? localizer::statusName(localizer::kStatuses[k]) : "-";
}

}  // namespace

std::string gapSummaryJson(const GapResult& r) {
  const std::size_t np = r.positions.size();
  Json js;
  js["scene"] = r.scene;
  js["scene_sha256"] = r.sceneSha256;
  if (!r.lengthUnit.empty()) js["length_unit"] = r.lengthUnit;
  js["overrides"] = r.overrides;
  js["glint_version"] = glintVersion();
  js["seed"] = r.seed;
  js["samples"] = r.samples;
  js["max_bounces"] = r.maxBounces;
  js["sampler"] = r.sampler;
  js["estimator"] = r.estimator;
  js["object"] = r.shape + ", " + r.material;
  if (!r.fixedObjects.empty()) js["fixed_objects"] = r.fixedObjects;
  {
    std::int64_t total = 0;
    auto per = nlohmann::ordered_json::object();
    for (const auto& [name, count] : r.nonFinite) per[name] = count, total += count;
    js["non_finite_samples"] = {{"total", total}, {"per_emitter", per}};
  }
  js["positions"] = np;
  js["layout_diameter_m"] = r.layoutDiameter;
  js["inputs"] = names(r.inputs);
  js["models"] = names(r.models);
  js["gain"] = r.gain.text();
  if (!r.gain.unknown()) {
    Json given;
    for (std::size_t in = 0; in < r.inputs.size(); ++in)
      for (std::size_t mo = 0; mo < r.models.size(); ++mo)
        given[gapInputName(r.inputs[in])][r.models[mo].name()] = orNull(r.givenGain[in * r.models.size() + mo]);
    js["given_gain"] = given;
  }
  if (!r.calibratedForm.empty()) {
    js["calibrated_model"] = {{"file", r.calibratedFile},
                              {"form", r.calibratedForm},
                              {"provenance", r.calibratedProvenance},
                              {"gap_positions_at_calibration_nodes", r.atCalibrationNodes}};
    if (!r.calibratedScene.empty()) js["calibrated_model"]["scene_differs"] = r.calibratedScene;
  }
  js["reference_points"] = "error: against the object's reference point; surface_error: against the surface point nearest "
                           "the estimate; glint_error: against the mean of the pairs' glint points (the surface points "
                           "of least range sum); glint_nearest_error: against the nearest pair's glint point";
  js["entries"] = Json::array();
  for (const auto& e : r.entries)
    js["entries"].push_back({{"input", e.input},
                             {"model", e.model},
                             {"method", e.method},
                             {"positions", e.positions},
                             {"ok_fraction", double(e.ok) / double(e.positions)},
                             {"statuses", statusCounts(e)},
                             {"error_m", statsJson(e.err)},
                             {"bias_m", {orNull(e.bias.x()), orNull(e.bias.y()), orNull(e.bias.z())}},
                             {"surface_error_m", statsJson(e.surf)},
                             {"glint_error_m", statsJson(e.glint)},
                             {"glint_nearest_error_m", statsJson(e.nearest)},
                             {"closest_reference", e.closest}});
  const GapEntry* best = r.bestIdealRaytrace();
  const GapEntry* cal = r.calibratedRaytrace();
  if (best) js["best_ideal_raytrace"] = {{"model", best->model}, {"method", best->method}, {"rms_m", best->err.rms}};
  if (cal) {
    js["calibrated_raytrace"] = {{"rms_m", cal->err.rms}, {"ok_fraction", double(cal->ok) / double(np)}};
    if (best) js["calibrated_improvement"] = best->err.rms / cal->err.rms;
  }
  if (!r.noiseBound.empty()) {
    std::vector<double> v;
    for (const double b : r.noiseBound)
      if (std::isfinite(b)) v.push_back(b);
    const GapEntry* cn = r.calibratedNoisy();
    js["noise_bound"] = {{"against", "the calibrated model"},
                         {"noise", "the scene's [noise] at each mean power"},
                         {"positions", v.size()},
                         {"sqrt_trace_m", statsJson(GapStats::of(v))},
                         {"calibrated_noisy_rms_m", cn && cn->ok ? orNull(cn->err.rms) : Json()}};
  }
  Json pj = Json::array();
  const std::size_t n = r.sensors.size();
  for (std::size_t k = 0; k < n * n; ++k)
    pj.push_back({{"emitter", r.sensors[k / n]}, {"receiver", r.sensors[k % n]}, {"exponent", orNull(r.exponent[k])}});
  js["range_sum_exponent"] = {{"global", orNull(r.globalExponent)}, {"ideal", 2.0}, {"pairs", pj}};
  Json ig;
  for (std::size_t mi = 0; mi < r.idealModels; ++mi) ig[r.models[mi].name()] = {{"abs_ln_ratio", statsJson(r.intensityGap[mi])}};
  js["intensity_gap"] = ig;
  js["npy"] = {{"file", "gap.npy"},
               {"shape", {np, r.inputs.size(), r.models.size(), r.methods.size(), gapNpyFields().size()}},
               {"axes", {"position", "input", "model", "method", "field"}},
               {"inputs", names(r.inputs)},
               {"models", names(r.models)},
               {"methods", r.methods},
               {"fields", gapNpyFields()},
               {"missing", "NaN (not run, unsupported or not ok)"}};
  return js.dump(2) + "\n";
}

std::string gapSummaryMarkdown(const GapResult& r) {
  const std::size_t np = r.positions.size();
  std::ostringstream md;
  md << "# Gap study: " << r.scene << "\n\n";
  md << np << " positions, " << r.shape << " (" << r.material << ")";
  if (!r.fixedObjects.empty()) {
    md << " beside " << r.fixedObjects.size() << " fixed object" << (r.fixedObjects.size() == 1 ? "" : "s") << " (";
    for (std::size_t i = 0; i < r.fixedObjects.size(); ++i) md << (i ? "; " : "") << r.fixedObjects[i];
    md << ")";
  }
  md << ", " << r.samples << " samples per emitter, seed " << r.seed
     << ". Errors in mm; "
     << "`vs surface` and `vs glint` measure the estimate against the nearest surface point and the mean glint point.\n\n";
  if (!r.gain.unknown())
    md << "The localisers were told the gain (`--gain " << r.gain.text() << "`; summary.json's given_gain has the values).\n\n";
  md << "| input | model | method | ok | RMS | median | p95 | max | RMS vs surface | RMS vs glint | closest to |\n";
  md << "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const auto& e : r.entries) {
    char okp[16];
    std::snprintf(okp, sizeof okp, "%.0f%%", 100.0 * double(e.ok) / double(np));
    // No estimate at any position: the status that says why (unidentifiable, insufficient, ...).
    md << "| " << e.input << " | " << e.model << " | " << e.method << " | " << okp << " | "
       << (e.ok == 0 ? dominantStatus(e) : mm(e.err.rms)) << " | "
       << mm(e.err.median) << " | " << mm(e.err.p95) << " | " << mm(e.err.max) << " | " << mm(e.surf.rms) << " | "
       << mm(e.glint.rms) << " | " << e.closest << " |\n";
  }
  md << "\n";
  auto round3 = [](double v) { return num(std::round(v * 1000) / 1000); };
  if (std::isfinite(r.globalExponent))
    md << "Range-sum law fitted to the ray-traced powers: P ~ s^-" << round3(r.globalExponent) << " (the ideal model has 2).";
  for (std::size_t mi = 0; mi < r.idealModels; ++mi) {
    const GapStats& s = r.intensityGap[mi];
    if (s.n)
      md << " Intensity gap to the " << r.models[mi].name() << " model after each position's best gain: median |ln ratio| "
         << round3(s.median) << ", max " << round3(s.max) << ".";
  }
  md << "\n";
  const GapEntry* best = r.bestIdealRaytrace();
  const GapEntry* cal = r.calibratedRaytrace();
  if (best)
    md << "\nBest ideal-model method on the ray-traced input: " << best->method << " (" << best->model << "), RMS "
       << mm(best->err.rms) << " mm.";
  if (cal)
    md << " Calibrated localiser: RMS " << mm(cal->err.rms) << " mm"
       << (best ? " (" + num(std::round(best->err.rms / cal->err.rms * 10) / 10) + "x lower)" : std::string()) << ".";
  md << "\n";
  if (!r.noiseBound.empty()) {
    std::vector<double> v;
    for (const double b : r.noiseBound)
      if (std::isfinite(b)) v.push_back(b);
    const GapStats s = GapStats::of(v);
    const GapEntry* cn = r.calibratedNoisy();
    md << "\nCramer-Rao bound against the calibrated model at the scene's [noise] (`glint crlb --model MODEL --noise scene`): "
       << "sqrt(trace) RMS " << mm(s.rms) << " mm, median " << mm(s.median) << " mm, max " << mm(s.max) << " mm over " << s.n
       << " of " << np << " positions";
    if (cn && cn->ok) md << "; the calibrated localiser on the noisy input: RMS " << mm(cn->err.rms) << " mm";
    md << ".\n";
  }
  return md.str();
}

void addGapFiles(FileSet& files, const scenes::SceneDesc& d, const GapResult& r, const std::string& dir) {
  GLINT_CHECK(r.complete, "writeGapFiles on an MPI worker's partial result");
  createFolder(dir, "--out");
  const fs::path p(dir);
  files.write((p / "gap.csv").string(), gapCsv(r));
  files.write((p / "gap.npy").string(), gapNpy(r));
  files.write((p / "pairs.csv").string(), pairsCsv(d, r));
  files.write((p / "summary.json").string(), gapSummaryJson(r));
  files.write((p / "summary.md").string(), gapSummaryMarkdown(r));
}

GapResult runGapToFolder(const scenes::SceneDesc& d, const GapOptions& o, const std::string& dir) {
  createFolder(dir, "--out");
  const fs::path p(dir);
  FileSet files;
  struct Stream : GapStream {
    FileSet& files;
    const fs::path& p;
    std::size_t csv = 0, npy = 0;
    bool begun = false;
    Stream(FileSet& f, const fs::path& dir) : files(f), p(dir) {}
    void rows(const GapResult& r, const std::vector<GapRow>& rows, std::size_t first, std::size_t count) override {
      if (!begun) {
        csv = files.begin((p / "gap.csv").string()), npy = files.begin((p / "gap.npy").string());
        files.append(csv, kGapCsvHeader);
        files.append(npy, npyHeader(npyShape(r), "<f8"));
        begun = true;
      }
      files.append(csv, gapCsvRows(r, rows, first, count));
      files.append(npy, gapNpyRows(rows));
    }
  } stream(files, p);
  GapResult r = runGap(d, o, &stream);
  if (!r.complete) return r;  // an MPI rank that only traced
  files.end(stream.csv);
  files.end(stream.npy);
  files.write((p / "pairs.csv").string(), pairsCsv(d, r));
  files.write((p / "summary.json").string(), gapSummaryJson(r));
  files.write((p / "summary.md").string(), gapSummaryMarkdown(r));
  files.commit();
  if (!r.journal.empty()) {
    std::error_code ec;
    fs::remove(r.journal, ec);  // every output is in place
  }
  return r;
}

void writeGapFiles(const scenes::SceneDesc& d, const GapResult& r, const std::string& dir) {
  const OutputFolder folder(dir, "--out");
  FileSet files;
  addGapFiles(files, d, r, dir);
  files.commit();
  if (!r.journal.empty()) {
    std::error_code ec;
    fs::remove(r.journal, ec);  // every output is in place
  }
}

namespace {

std::vector<std::string> splitCsv(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') out.push_back(cur), cur.clear();
    else cur += c;
  }
  out.push_back(cur);
  return out;
}

// Opens a gap folder's CSV file and reads its header: the column of each name; InputError
// naming the file (and line 1) when it cannot be opened or lacks a column of `need`.
std::map<std::string, std::size_t> openCsv(const std::string& path, std::ifstream& in, std::vector<std::string>& head,
                                           std::initializer_list<const char*> need) {
  in.open(path);
  if (!in) throw InputError(path + ": cannot open (run glint gap first)");
  std::string line;
  std::getline(in, line);
  head = splitCsv(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  for (const char* n : need)
    if (!col.count(n)) throw InputError(path + ":1: header has no column \"" + std::string(n) + "\"");
  return col;
}

GapStats statsFrom(const nlohmann::json& j, std::size_t n) {
  GapStats s;
  s.n = n;
  auto v = [&](const char* k) { return j.contains(k) && j[k].is_number() ? j[k].get<double>() : NAN; };
  s.mean = v("mean"), s.median = v("median"), s.rms = v("rms"), s.p95 = v("p95"), s.max = v("max");
  return s;
}

localizer::Status statusFromName(const std::string& name, const std::string& where) {
  for (auto st : localizer::kStatuses)
    if (name == localizer::statusName(st)) return st;
  throw InputError(where + ": unknown status \"" + name + "\"");
}

template <class T>
std::size_t indexIn(std::vector<T>& v, const T& x) {
  const auto it = std::find(v.begin(), v.end(), x);
  if (it != v.end()) return std::size_t(it - v.begin());
  v.push_back(x);
  return v.size() - 1;
}

// The run's description, entries and fitted laws from summary.json (after gap.csv: the
// models are known).
void readSummary(const std::string& path, GapResult& r) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open (run glint gap first)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
    r.scene = j.at("scene").get<std::string>();
    r.sceneSha256 = j.value("scene_sha256", "");
    r.lengthUnit = j.value("length_unit", "");
    if (!r.lengthUnit.empty() && !scenes::parseLengthUnit(r.lengthUnit))
      throw InputError(path + ": length_unit: \"" + r.lengthUnit + "\" is not m, cm or mm");
    r.overrides = j.value("overrides", std::vector<std::string>{});
    r.seed = j.value("seed", std::uint64_t(0));
    r.samples = j.value("samples", std::int64_t(0));
    r.maxBounces = j.value("max_bounces", std::int64_t(0));
    r.sampler = j.value("sampler", "");
    r.estimator = j.value("estimator", "emitter");  // summaries written before the key: the emitter side
    const std::string object = j.value("object", "");
    const auto comma = object.find(", ");
    r.shape = object.substr(0, comma);
    r.material = comma == std::string::npos ? "" : object.substr(comma + 2);
    r.fixedObjects = j.value("fixed_objects", std::vector<std::string>{});
    if (j.contains("non_finite_samples") && j.at("non_finite_samples").contains("per_emitter"))
      for (const auto& item : j.at("non_finite_samples").at("per_emitter").items())
        r.nonFinite.emplace_back(item.key(), item.value().get<std::int64_t>());
    r.layoutDiameter = j.value("layout_diameter_m", 0.0);
    for (const auto& e : j.at("entries")) {
      GapEntry g;
      g.input = e.at("input").get<std::string>(), g.model = e.at("model").get<std::string>(), g.method = e.at("method").get<std::string>();
      g.positions = e.at("positions").get<std::size_t>();
      g.ok = std::size_t(std::llround(e.at("ok_fraction").get<double>() * double(g.positions)));
      g.statuses.assign(std::size(localizer::kStatuses), 0);
      if (e.contains("statuses"))
        for (std::size_t k = 0; k < g.statuses.size(); ++k)
          g.statuses[k] = e["statuses"].value(localizer::statusName(localizer::kStatuses[k]), std::size_t(0));
      g.err = statsFrom(e.at("error_m"), g.ok), g.surf = statsFrom(e.at("surface_error_m"), g.ok);
      g.glint = statsFrom(e.at("glint_error_m"), g.ok), g.nearest = statsFrom(e.at("glint_nearest_error_m"), g.ok);
      const auto& b = e.at("bias_m");
      for (int k = 0; k < 3; ++k) g.bias[k] = b[std::size_t(k)].is_number() ? b[std::size_t(k)].get<double>() : NAN;
      g.closest = e.value("closest_reference", "");
      r.entries.push_back(g);
    }
    const auto& rs = j.at("range_sum_exponent");
    r.globalExponent = rs.at("global").is_number() ? rs.at("global").get<double>() : NAN;
    for (const auto& pe : rs.at("pairs")) r.exponent.push_back(pe.at("exponent").is_number() ? pe.at("exponent").get<double>() : NAN);
    for (std::size_t mi = 0; mi < r.idealModels; ++mi)
      r.intensityGap.push_back(statsFrom(j.at("intensity_gap").at(r.models[mi].name()).at("abs_ln_ratio"), 1));
    if (j.contains("calibrated_model")) {
      const auto& c = j["calibrated_model"];
      r.calibratedFile = c.value("file", ""), r.calibratedForm = c.value("form", ""), r.calibratedProvenance = c.value("provenance", "");
      r.atCalibrationNodes = c.value("gap_positions_at_calibration_nodes", std::size_t(0));
      r.calibratedScene = c.value("scene_differs", "");
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not a glint gap summary (" + std::string(e.what()) + ")");
  }
}

}  // namespace

GapResult readGapFiles(const std::string& dir) {
  GapResult r;
  const std::string path = (fs::path(dir) / "gap.csv").string();
  std::ifstream in;
  std::vector<std::string> head;
  std::map<std::string, std::size_t> col = openCsv(path, in, head,
                                                   {"position", "input", "model", "method", "status", "x", "y", "z", "scale", "residual",
                                                    "true_x", "true_y", "true_z", "error_x", "error_y", "error_z", "surface_dx",
                                                    "surface_dy", "surface_dz", "glint_dx", "glint_dy", "glint_dz", "glint_nearest_error"});
  std::string line;
  struct Parsed {
    std::size_t position, input, model, method;
    GapRow row;
  };
  std::vector<Parsed> parsed;
  std::vector<std::string> inputs, models;
  auto number = [](const std::string& s) { return s.empty() ? std::nan("") : std::strtod(s.c_str(), nullptr); };
  for (std::size_t li = 2; std::getline(in, line); ++li) {
    const auto f = splitCsv(line);
    const std::string where = path + ":" + std::to_string(li);
    if (f.size() != head.size()) throw InputError(where + ": expected " + std::to_string(head.size()) + " fields");
    auto v3 = [&](const char* a, const char* b, const char* c) {
      return Vec3(number(f[col[a]]), number(f[col[b]]), number(f[col[c]]));
    };
    Parsed p;
    p.position = std::size_t(std::strtoull(f[col["position"]].c_str(), nullptr, 10));
    p.input = indexIn(inputs, f[col["input"]]);
    p.model = indexIn(models, f[col["model"]]);
    p.method = indexIn(r.methods, f[col["method"]]);
    p.row.present = true;
    p.row.est.status = statusFromName(f[col["status"]], where);
    p.row.est.position = v3("x", "y", "z");
    p.row.est.scale = number(f[col["scale"]]), p.row.est.residual = number(f[col["residual"]]);
    p.row.truth = v3("true_x", "true_y", "true_z");
    p.row.err = v3("error_x", "error_y", "error_z");
    p.row.surf = v3("surface_dx", "surface_dy", "surface_dz");
    p.row.glint = v3("glint_dx", "glint_dy", "glint_dz");
    p.row.glintNearest = number(f[col["glint_nearest_error"]]);
    parsed.push_back(p);
  }
  for (const auto& name : inputs) {
    GapInput in = name == "ideal" ? GapInput::Ideal : name == "raytrace" ? GapInput::Raytrace : GapInput::Noisy;
    if (name != "ideal" && name != "raytrace" && name != "noisy") throw InputError(path + ": unknown input \"" + name + "\"");
    r.inputs.push_back(in);
  }
  for (const auto& name : models) {
    AssumedModel m;
    m.calibrated = name == "calibrated";
    if (!m.calibrated) {
      const auto im = optics::parseIdealModel(name);
      if (!im) throw InputError(path + ": unknown model \"" + name + "\"");
      m.ideal = *im;
      ++r.idealModels;
    }
    r.models.push_back(m);
  }
  std::size_t np = 0;
  for (const auto& p : parsed) np = std::max(np, p.position + 1);
  r.positions.assign(np, Vec3::Constant(NAN));
  r.rows.assign(np * r.inputs.size() * r.models.size() * r.methods.size(), GapRow{});
  for (const auto& p : parsed) {
    r.positions[p.position] = p.row.truth;
    r.rows[((p.position * r.inputs.size() + p.input) * r.models.size() + p.model) * r.methods.size() + p.method] = p.row;
  }
  // The run's description and summary, when summary.json is there (the plots need gap.csv only).
  const std::vector<std::string> methods = r.methods;
  if (fs::exists(fs::path(dir) / "summary.json")) readSummary((fs::path(dir) / "summary.json").string(), r);
  r.methods = methods;
  r.complete = true;
  return r;
}

scenes::LengthUnit gapLengthUnit(const std::string& dir) {
  const std::string path = (fs::path(dir) / "summary.json").string();
  std::ifstream in(path);
  if (!in) return scenes::LengthUnit::Centimetre;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("length_unit")) return scenes::LengthUnit::Centimetre;
  const auto u = j["length_unit"].is_string() ? scenes::parseLengthUnit(j["length_unit"].get<std::string>()) : std::nullopt;
  if (!u) throw InputError(path + ": length_unit: expected \"m\", \"cm\" or \"mm\"");
  return *u;
}

GapPairs readGapPairs(const std::string& dir) {
  const std::string path = (fs::path(dir) / "pairs.csv").string();
  std::ifstream in;
  std::vector<std::string> head;
  std::map<std::string, std::size_t> col =
      openCsv(path, in, head, {"position", "x", "y", "z", "emitter", "receiver", "range_sum_m", "raytrace", "stderr", "exponent"});
  std::string line;
  GapPairs out;
  for (const auto& h : head)
    if (h.rfind("ratio_", 0) == 0) {
      const std::string m = h.substr(6);
      if (!col.count("ideal_" + m) || !col.count("gain_" + m)) throw InputError(path + ":1: ratio_" + m + " without ideal_" + m + " and gain_" + m);
      out.models.push_back(m);
    }
  for (std::size_t li = 2; std::getline(in, line); ++li) {
    const auto f = splitCsv(line);
    const std::string where = path + ":" + std::to_string(li);
    if (f.size() != head.size()) throw InputError(where + ": expected " + std::to_string(head.size()) + " fields");
    auto number = [&](const std::string& name) {  // an empty field: no value (NaN)
      const std::string& t = f[col.at(name)];
      if (t.empty()) return std::nan("");
      char* end = nullptr;
      const double v = std::strtod(t.c_str(), &end);
      if (end != t.c_str() + t.size()) throw InputError(where + ": " + name + ": \"" + t + "\" is not a number");
      return v;
    };
    GapPairs::Row r;
    const double pos = number("position");
    if (!(pos >= 0) || pos != std::floor(pos) || pos > 1e15) throw InputError(where + ": position: expected an index");
    r.position = std::size_t(pos);
    r.truth = Vec3(number("x"), number("y"), number("z"));
    r.emitter = f[col["emitter"]], r.receiver = f[col["receiver"]];
    r.rangeSum = number("range_sum_m"), r.power = number("raytrace"), r.stderr_ = number("stderr"), r.exponent = number("exponent");
    for (const auto& m : out.models) {
      r.ideal.push_back(number("ideal_" + m));
      r.gain.push_back(number("gain_" + m));
      r.ratio.push_back(number("ratio_" + m));
    }
    out.rows.push_back(std::move(r));
  }
  if (out.rows.empty()) throw InputError(path + ": no rows");
  return out;
}

}  // namespace glint::studies
