#include <array>
#include "glint/studies/report.h"

#include <cmath>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "glint/optics/error.h"
#include "glint/scenes/build.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"
#include "glint/studies/localize.h"
#include "glint/studies/pictures.h"

namespace glint::studies {

namespace fs = std::filesystem;

namespace {

std::string esc(const std::string& s) { return render::xmlEscaped(s); }

std::string fmt(double v, const char* f = "%.4g") {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string mm(double v) { return formatMillimetres(v); }

// The study in DIR/gap when it is this scene's (same bytes and overrides), else nothing.
bool reusable(const scenes::SceneDesc& d, const fs::path& gapDir) {
  if (!fs::exists(gapDir / "summary.json") || !fs::exists(gapDir / "gap.csv")) return false;
  try {
    std::ifstream js((gapDir / "summary.json").string());
    const auto j = nlohmann::json::parse(js);
    return j.value("scene_sha256", "") == sha256Hex(d.source) && j.value("overrides", std::vector<std::string>{}) == d.overrides;
  } catch (const std::exception&) {
    return false;
  }
}

void sceneSection(std::ostringstream& h, const scenes::SceneDesc& d, const Vec3& pos, double unit, const std::string& un) {
  h << "<h2 id=\"scene\">Scene</h2>\n<p>" << d.sensors.size() << " sensors in the plane (lengths in " << un << "); the object is a "
    << scenes::shapeName(d.object.shape);
  if (scenes::isMesh(d.object.shape)) h << " (" << esc(d.object.mesh) << ")";
  else h << " of radius " << fmt(d.object.radius_m() / unit) << " " << un;
  h << " with a " << scenes::materialName(d.material.model) << " surface (reflectance " << fmt(d.material.reflectance) << ")";
  for (const auto& f : d.fixedObjects) {
    const Vec3 fp = f.object.position_m / unit;
    h << "; fixed beside it, objects[" << f.index << "]: a " << scenes::shapeName(f.object.shape) << " ("
      << esc(scenes::describe(f.material)) << ") at (" << fmt(fp.x()) << ", " << fmt(fp.y()) << ", " << fmt(fp.z()) << ") " << un;
  }
  h << "; " << d.positions.size() << " sweep position" << (d.positions.size() == 1 ? "" : "s") << ", the first at ("
    << fmt(pos.x() / unit) << ", " << fmt(pos.y() / unit) << ", " << fmt(pos.z() / unit) << ") " << un << ". Simulation: "
    << scenes::simulationModelName(d.simulation.model) << ", " << d.simulation.samples << " samples per emitter, "
    << d.simulation.maxBounces << " bounces, seed " << d.simulation.seed << ", " << scenes::samplerName(d.simulation.sampler)
    << " sampler" << (d.simulation.bidirectional ? ", bidirectional estimator" : "") << ". The gap study has " << d.gapSweep().size()
    << " positions.";
  if (d.board)
    h << " A " << fmt(d.board->width_m / unit) << " x " << fmt(d.board->height_m / unit) << " " << un << " board ("
      << scenes::materialName(d.board->material.model) << ").";
  if (d.cover) h << " An IR window of index " << fmt(d.cover->index) << ", " << fmt(d.cover->thickness_m / unit) << " " << un << " thick.";
  h << "</p>\n<table>\n<tr><th>sensor</th><th>position (" << un << ")</th><th>emitter I0 (W/sr)</th><th>m</th><th>cutoff (deg)</th>"
       "<th>receiver area (m^2)</th><th>n</th><th>cutoff (deg)</th><th>responsivity (A/W)</th></tr>\n";
  // A lone emitter has no receiver columns and a lone receiver no emitter columns ("-").
  for (const auto& sd : d.sensors) {
    const Vec3 p = sd.position_m / unit;
    h << "<tr><td>" << esc(sd.name) << "</td><td>(" << fmt(p.x()) << ", " << fmt(p.y()) << ", " << fmt(p.z()) << ")</td>";
    if (sd.emits())
      h << "<td>" << fmt(sd.emitter.intensity_W_sr()) << "</td><td>" << (sd.emitter.pattern() ? std::string("table") : fmt(sd.emitter.exponent()))
        << "</td><td>" << fmt(radToDeg(sd.emitter.cutoff_rad())) << "</td>";
    else
      h << "<td>-</td><td>-</td><td>-</td>";
    if (sd.receives())
      h << "<td>" << fmt(sd.receiver.area_m2()) << "</td><td>" << (sd.receiver.pattern() ? std::string("table") : fmt(sd.receiver.exponent()))
        << "</td><td>" << fmt(radToDeg(sd.receiver.cutoff_rad())) << "</td><td>" << fmt(sd.receiver.responsivity_A_W()) << "</td>";
    else
      h << "<td>-</td><td>-</td><td>-</td><td>-</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";
}

// The pictures of the report, beside report.html, into `files` (published with the page).
struct Pictures {
  bool traced = false;
  int sliceCells = 0;
  std::int64_t sliceSamples = 0;
  std::vector<std::string> gapImages;
  // The two intensity maps' pairs (emitter, receiver): the first cross pair and the first
  // sensor's self pair, or for separate parts the first and the last measured pair.
  std::array<std::pair<std::size_t, std::size_t>, 2> maps{};
  std::array<std::string, 2> mapCaptions;
  std::string overlayPair;  // the spheroid's pair, "E -> R"
  std::string ext = ".png";  // the plots' file extension
  std::string overlayReadings;  // what the overlays' estimates were computed from
  std::string objectCaption;    // snapshot-object.png's
  std::string precision;        // the precision section's paragraph
  std::string precisionCaption; // crlb's
};

// The report's Cramer-Rao bound. With the scene's [noise] and the gap study's calibrated model
// still readable, unchanged (its provenance the one summary.json records) and of this scene's
// light (modelSceneWarning), the bound
// against that model at the scene's noise, as `glint plot crlb --noise scene --model MODEL`
// draws it, with its figures at the gap study's positions; otherwise the ideal sum model at
// 1 % noise, gain unknown. Not copyable: options.calibrated points into cal.
struct Precision {
  std::optional<localizer::CalibratedModel> cal;
  CrlbOptions options;
  std::string html;
  Precision() = default;
  Precision(const Precision&) = delete;
  Precision& operator=(const Precision&) = delete;
};

void idealPrecision(const scenes::SceneDesc& d, const std::string& why, Precision& p) {
  p.options.noise.rel = 0.01;
  p.options.gain = d.simulation.gain;
  p.html = "<p>The Cramer-Rao bound of the position for the noise model glint assumes here: "
           "independent Gaussian noise on every measured power with sigma = 1 % of the power, the gain unknown (the bound is the "
           "position block of the inverse Fisher matrix of (p, ln g), localizer/crlb.h); and the geometric dilution of precision of the "
           "range sums, which does not depend on the noise or the gain. Grey cells: singular (the layout cannot tell positions apart "
           "there). <code>glint plot crlb</code> draws it for other noise levels and for a known gain." +
           why + "</p>\n";
}

void choosePrecision(const scenes::SceneDesc& d, const GapResult& gap, Precision& p) {
  if (!d.noise) return idealPrecision(d, "", p);
  const std::string file = gap.calibratedFile;
  if (file.empty())
    return idealPrecision(d, " The scene's <code>[noise]</code> bounds a calibrated localiser's precision: with a study run by "
                             "<code>glint gap --calibrated MODEL</code> in this folder's <code>gap/</code>, this section draws that bound.", p);
  try {
    p.cal = loadModelFor(file, arrayOf(d));
  } catch (const std::exception& e) {
    return idealPrecision(d, " The gap study's calibrated model could not be read, so its bound at the scene's <code>[noise]</code> "
                             "is not drawn here: " + esc(e.what()) + ".", p);
  }
  if (p.cal->provenance != gap.calibratedProvenance) {
    p.cal.reset();
    return idealPrecision(d, " The gap study's calibrated model " + esc(file) + " has changed since the study ran (its provenance is "
                             "not the one summary.json records), so its bound at the scene's <code>[noise]</code> is not drawn here.", p);
  }
  if (const std::string w = modelSceneWarning(*p.cal, d, file); !w.empty()) {
    p.cal.reset();
    return idealPrecision(d, " The gap study's calibrated model is not of this scene's light, so its bound is not this board's and is "
                             "not drawn here: " + esc(w) + ".", p);
  }
  p.options = crlbOptionsOf(d, parseNoiseChoice("--noise", "scene", d), std::nullopt, localizer::ForwardModel::Sum, &*p.cal);
  const CrlbResult at = crlbOver(arrayOf(d), gap.positions, p.options);
  std::vector<double> v;
  for (const auto& c : at.bounds)
    if (c.ok && std::isfinite(c.sqrtTrace)) v.push_back(c.sqrtTrace);
  std::ostringstream h;
  h << "<p>The Cramer-Rao bound of the position against the gap study's calibrated model (<code>" << esc(file) << "</code>, "
    << esc(gap.calibratedForm) << " form) at the scene's own <code>[noise]</code>: each power's sigma is the photodiode's reading "
    << "model at that power (shot noise of the signal and the background, read noise, the ADC step; docs/physics.md), the gain "
    << (p.options.gainUnknown ? "unknown" : "known") << " (localizer/crlb.h); the precision this board's physics and photodiodes allow. "
    << "It is known inside the calibrated box only (grey cells: outside it, or singular). Beside it the geometric dilution of "
    << "precision of the range sums, which does not depend on the noise or the gain.";
  if (!v.empty()) {
    const GapStats s = GapStats::of(v);
    h << " At " << s.n << " of the gap study's " << gap.positions.size() << " positions: sqrt(trace) RMS " << mm(s.rms) << " mm, median "
      << mm(s.median) << " mm, max " << mm(s.max) << " mm";
    const GapEntry* cn = gap.calibratedNoisy();
    if (cn && cn->ok) h << "; the calibrated localiser on the noisy input: RMS " << mm(cn->err.rms) << " mm";
    h << ".";
  }
  h << " <code>glint crlb --model " << esc(file) << " --noise scene</code> writes it per position.</p>\n";
  p.html = h.str();
}

// snapshot-object.png: the object from below, coloured by where the light of the default
// pair that reaches its receiver last reflected (diffuse materials: the ray tracer's object
// map), with the pair's glint point; a mirror shows the glint points of every measured pair.
std::string writeObjectSnapshot(const scenes::SceneDesc& d, const scenes::ObjectGeometry& g, const Vec3& pos, const OverlayRequest& req,
                                render::SnapshotOptions so, int threads, render::Image& img) {
  so.camera = objectCloseUp(d, g, pos);
  so.lobes = false, so.sweepBox = false, so.axes = false;
  render::Overlays ov;
  const std::size_t e = std::size_t(req.emitter), r = std::size_t(req.receiver);
  const std::string pair = d.sensors[e].name + " -> " + d.sensors[r].name;
  std::string caption;
  if (d.material.model == scenes::MaterialModel::Mirror) {
    ov.glints = glintPoints(d, g, pos);
    caption = "The object seen from below at sweep position 0 with the glint point of every measured pair (cyan): a mirror "
              "returns each pair's light from its glint point only.";
  } else {
    ov.objectColours = objectIrradiance(d, g, 0, pos, e, threads, r);
    ov.glints = glintPoints(d, g, pos, std::make_pair(e, r));
    caption = "The object seen from below at sweep position 0, coloured by where the light of " + pair +
              " that reaches the receiver last reflected (ray-traced, W/m^2, log scale over three decades; grey: none), and the "
              "pair's glint point (cyan), where the ideal model's spheroid touches the object.";
  }
  img = render::renderSnapshot(d, g, pos, so, ov);
  return caption;
}
Pictures writePictures(const scenes::SceneDesc& d, const GapResult& gap, const GapPairs& pairs, const fs::path& dir, const ReportOptions& o,
                       FileSet& files) {
  auto writeImage = [&](const std::string& path, const render::Image& img) { files.write(path, render::pngBytes(img)); };
  Pictures out;
  out.ext = plotExtension(o.figures);
  auto writeFigure = [&](const std::string& stem, const render::Figure& f) { files.write((dir / (stem + out.ext)).string(), f.encode(o.figures)); };
  const double unit = scenes::toMetres(1.0, d.units);
  const std::string un = scenes::unitName(d.units);
  const scenes::ObjectGeometry g = scenes::buildObject(d);
  const Vec3 pos = d.positions.at(0);
  render::SnapshotOptions so;
  so.width = o.width, so.height = o.width * 3 / 4;
  writeImage((dir / "snapshot.png").string(), render::renderSnapshot(d, g, pos, so));
  OverlayRequest req;
  req.estimates = req.curves = req.spheroid = req.rays = true;
  defaultPair(d, req);
  // The overlays show what the localisers make of the physics: ray-traced readings, whatever
  // the scene's own simulation model.
  scenes::SceneDesc traced = d;
  traced.simulation.model = scenes::SimulationModel::Raytrace;
  const auto readings = readingsAt(traced, 0, pos, o.threads);
  out.overlayReadings = "the ray-traced readings (" + std::to_string(d.simulation.samples) + " samples per emitter)";
  writeImage((dir / "snapshot-overlays.png").string(), render::renderSnapshot(d, g, pos, so, makeOverlays(d, g, 0, pos, readings, req)));
  render::Image objectImage;
  out.objectCaption = writeObjectSnapshot(d, g, pos, req, so, o.threads, objectImage);
  writeImage((dir / "snapshot-object.png").string(), objectImage);
  scenes::SceneDesc dm = d;  // the intensity maps of a ray-traced scene: a coarser slice, fewer samples
  Slice s = defaultSlice(d);
  out.traced = d.simulation.model == scenes::SimulationModel::Raytrace;
  if (out.traced) {
    s.n = 17;
    dm.simulation.samples = std::min<std::int64_t>(d.simulation.samples, 10000);
  }
  out.sliceCells = s.n, out.sliceSamples = dm.simulation.samples;
  const std::size_t n = d.sensors.size();
  out.maps = {std::pair<std::size_t, std::size_t>{0, std::min<std::size_t>(1, n - 1)}, {0, 0}};
  out.mapCaptions = {"the first cross pair", "the first sensor's self pair"};
  if (d.separateParts() || !d.pairMask.empty()) {
    std::vector<std::pair<std::size_t, std::size_t>> measured;
    for (std::size_t k = 0; k < n * n; ++k)
      if (d.measured(k / n, k % n)) measured.push_back({k / n, k % n});
    out.maps = {measured.front(), measured.back()};
    for (int i = 0; i < 2; ++i)
      out.mapCaptions[std::size_t(i)] = std::string(i ? "the last" : "the first") + " measured pair, " +
                                        d.sensors[out.maps[std::size_t(i)].first].name + " -> " + d.sensors[out.maps[std::size_t(i)].second].name;
  }
  const auto maps = intensityMapPlots(dm, {{int(out.maps[0].first), int(out.maps[0].second)}, {int(out.maps[1].first), int(out.maps[1].second)}}, s,
                                o.threads, 1200, 900);
  writeFigure("intensity-cross", maps[0]);
  writeFigure("intensity-self", maps[1]);
  out.overlayPair = d.sensors[std::size_t(req.emitter)].name + " -> " + d.sensors[std::size_t(req.receiver)].name;
  if (out.traced) writeFigure("irradiance", irradianceMapPlot(d, 0, 48, o.threads, 1400, 800));
  for (const auto& [stem, fig] : gapPlots(gap, "raytrace", "sum", unit, un)) {
    writeFigure(stem, fig);
    out.gapImages.push_back(stem);
  }
  for (const auto& [stem, fig] : pairPlots(pairs, "sum", unit, un)) writeFigure(stem, fig);
  Precision prec;
  choosePrecision(d, gap, prec);
  out.precision = prec.html;
  out.precisionCaption = prec.cal ? "sqrt(trace CRLB) in mm against the calibrated model (left) and GDOP (right) at the intensity maps' "
                                    "height, over the calibrated box and the sensors, sensors marked."
                                  : "sqrt(trace CRLB) in mm (left) and GDOP (right) over the intensity maps' slice, sensors marked.";
  Slice cs = defaultSlice(d);
  cs.n = 25;
  writeFigure("crlb", crlbMapPlot(d, cs, prec.options, 1800, 820));
  writeFigure("layout", layoutPlot({layoutPanelOf(d, pos, "sensor layout")}, unit, un, 1000, 900));
  return out;
}

}  // namespace

std::string gapSummaryHtml(const GapResult& r) {
  const std::size_t np = r.positions.size();
  std::ostringstream h;
  h << "<h3>Gap study: " << esc(r.scene) << "</h3>\n<p>" << np << " positions, " << esc(r.shape) << " (" << esc(r.material) << "), "
    << r.samples << " samples per emitter, seed " << r.seed << ". Errors in mm; <code>vs surface</code> and <code>vs glint</code> "
    << "measure the estimate against the nearest surface point and the mean glint point.</p>\n";
  h << "<table>\n<tr><th>input</th><th>model</th><th>method</th><th>ok</th><th>RMS</th><th>median</th><th>p95</th><th>max</th>"
       "<th>RMS vs surface</th><th>RMS vs glint</th><th>closest to</th></tr>\n";
  for (const auto& e : r.entries) {
    h << "<tr><td>" << esc(e.input) << "</td><td>" << esc(e.model) << "</td><td>" << esc(e.method) << "</td><td>"
      << fmt(100.0 * double(e.ok) / double(np), "%.0f%%") << "</td><td>" << mm(e.err.rms) << "</td><td>" << mm(e.err.median)
      << "</td><td>" << mm(e.err.p95) << "</td><td>" << mm(e.err.max) << "</td><td>" << mm(e.surf.rms) << "</td><td>"
      << mm(e.glint.rms) << "</td><td>" << esc(e.closest) << "</td></tr>\n";
  }
  h << "</table>\n<p>";
  if (std::isfinite(r.globalExponent))
    h << "Range-sum law fitted to the ray-traced powers: P ~ s<sup>-" << fmt(r.globalExponent, "%.3f") << "</sup> (the ideal model has 2).";
  for (std::size_t mi = 0; mi < r.idealModels && mi < r.intensityGap.size(); ++mi) {
    const GapStats& s = r.intensityGap[mi];
    if (s.n)
      h << " Intensity gap to the " << esc(r.models[mi].name()) << " model after each position's best gain: median |ln ratio| "
        << fmt(s.median, "%.3f") << ", max " << fmt(s.max, "%.3f") << ".";
  }
  const GapEntry* best = r.bestIdealRaytrace();
  const GapEntry* cal = r.calibratedRaytrace();
  if (best) h << " Best ideal-model method on the ray-traced input: " << esc(best->method) << " (" << esc(best->model) << "), RMS " << mm(best->err.rms) << " mm.";
  if (cal) {
    h << " Calibrated localiser: RMS " << mm(cal->err.rms) << " mm";
    if (best) h << " (" << fmt(best->err.rms / cal->err.rms, "%.1f") << "x lower)";
    h << ".";
  }
  h << "</p>\n";
  return h.str();
}

namespace {

// Everything the study warns about: the scene's findings, the layout's identifiability, each
// method's positions without an estimate (by status), positions where no receiver sees
// light, and whether the calibrated model was judged on its own calibration positions.
void warningsSection(std::ostringstream& h, const scenes::SceneDesc& d, const GapResult& gap, const GapPairs& pairs) {
  h << "<h2 id=\"warnings\">Warnings</h2>\n<ul>\n";
  std::size_t n = 0;
  auto item = [&](const std::string& text) { h << "<li>" << esc(text) << "</li>\n", ++n; };
  for (const auto& w : sceneWarnings(d)) item(w);
  const SceneIdentifiability id = identifiabilityOf(d);
  if (!id.unknownGain.identifiable) item("With the gain unknown the layout is " + identifiabilityLine(id.unknownGain));
  if (!id.knownGain.identifiable) item("With the gain known the layout is " + identifiabilityLine(id.knownGain));
  for (const auto& e : gap.entries) {
    std::string parts;
    for (std::size_t k = 0; k < e.statuses.size(); ++k)
      if (e.statuses[k] && localizer::kStatuses[k] != localizer::Status::Ok)
        parts += std::string(parts.empty() ? "" : ", ") + localizer::statusName(localizer::kStatuses[k]) + " at " + std::to_string(e.statuses[k]);
    if (!parts.empty())
      item(e.method + " (" + e.input + " input, " + e.model + " model): no estimate at " + std::to_string(e.positions - e.ok) + " of " +
           std::to_string(e.positions) + " positions (" + parts + ")");
    if (e.inPlane) item(inPlaneSentence(e.method + " (" + e.input + " input, " + e.model + " model)", e.inPlane, e.ok));
    if (e.onBoxFace)
      item(boxFaceSentence(e.method + " (" + e.input + " input, " + e.model + " model)", gap.calibratedLo, gap.calibratedHi, e.onBoxFace, e.ok));
  }
  std::map<std::size_t, bool> lit;
  for (const auto& r : pairs.rows) lit[r.position] = lit[r.position] || r.power > 0;
  std::size_t dark = 0;
  for (const auto& [pos, any] : lit) dark += !any;
  if (dark) item(std::to_string(dark) + " of " + std::to_string(lit.size()) + " sweep positions leave every receiver dark");
  if (!gap.calibratedFile.empty())
    item(gap.atCalibrationNodes ? "The calibrated model is judged at " + std::to_string(gap.atCalibrationNodes) +
                                      " of its own calibration positions: those are not held out"
                                : "The calibrated model is judged on positions held out from its calibration");
  if (!gap.calibratedScene.empty()) item("The calibrated localiser's model: " + gap.calibratedScene);
  if (!n) h << "<li>none</li>\n";
  h << "</ul>\n";
}

std::string reportPage(const scenes::SceneDesc& d, const GapResult& gap, const GapPairs& pairs, const Pictures& pics, ReportSummary& sum) {
  const double unit = scenes::toMetres(1.0, d.units);
  const std::string un = scenes::unitName(d.units);
  const Vec3 pos = d.positions.at(0);
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>glint report: " << esc(d.path)
    << "</title>\n<style>\nbody{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;color:#222}\n"
       "img{max-width:100%;border:1px solid #ccc;margin:0.5em 0}\ntable{border-collapse:collapse;margin:1em 0;font-size:0.9em}\n"
       "td,th{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right}\nth{background:#eee}\n"
       "td:nth-child(-n+3){text-align:left}\ncode{background:#f3f3f3;padding:0 0.2em}\nfigcaption{font-size:0.9em;color:#555}\n"
       "@page{size:A4;margin:15mm}\n@media print{body{max-width:none;margin:0}h2{break-before:page}figure{break-inside:avoid;margin:0.5em 0}}\n"
       "</style>\n</head>\n<body>\n";
  h << "<h1>glint report: " << esc(d.path) << "</h1>\n";
  h << "<p>glint " << esc(glintVersion()) << ", scene sha256 <code>" << sha256Hex(d.source) << "</code>";
  for (const auto& ov : d.overrides) h << ", <code>--set " << esc(ov) << "</code>";
  h << ".</p>\n";
  h << "<p>Contents: <a href=\"#scene\">scene</a> · <a href=\"#warnings\">warnings</a> · <a href=\"#snapshots\">snapshots</a> · <a href=\"#object\">where the light reflects</a> · "
       "<a href=\"#intensity\">intensity maps</a> · <a href=\"#gap\">gap study</a> · <a href=\"#precision\">precision</a> · "
       "<a href=\"#layout\">layout</a></p>\n";
  sceneSection(h, d, pos, unit, un);
  warningsSection(h, d, gap, pairs);
  auto fig = [&](const std::string& file, const std::string& caption) {
    h << "<figure><img src=\"" << esc(file) << "\" alt=\"" << esc(caption) << "\"><figcaption>" << esc(caption)
      << "</figcaption></figure>\n";
    ++sum.images;
  };
  h << "<h2 id=\"snapshots\">Snapshots</h2>\n";
  fig("snapshot.png", "The scene at sweep position 0: emitters (red discs) and receivers (blue squares), the emitters' cos^m "
                      "lobes, the object.");
  fig("snapshot-overlays.png", "With overlays: ray paths coloured by carried power, the iso-intensity spheroid of pair " + pics.overlayPair + ", the intersection curves of the sensor triangles, the truth (black) and each method's estimate from " + pics.overlayReadings + ".");
  h << "<h2 id=\"object\">Where the light reflects</h2>\n";
  fig("snapshot-object.png", pics.objectCaption);
  h << "<h2 id=\"intensity\">Intensity maps</h2>\n";
  const std::string note = pics.traced ? " (ray-traced with " + std::to_string(pics.sliceSamples) + " samples per emitter on a " +
                                             std::to_string(pics.sliceCells) + " x " + std::to_string(pics.sliceCells) + " slice)"
                                       : "";
  fig("intensity-cross" + pics.ext, "Power of " + pics.mapCaptions[0] + " over a slice of the sweep, log colour scale" + note + ".");
  fig("intensity-self" + pics.ext, "Power of " + pics.mapCaptions[1] + " over the same slice" + note + ".");
  if (pics.traced) fig("irradiance" + pics.ext, "The ray tracer's reflected irradiance on the sensor plane, one panel per emitter.");
  h << "<h2 id=\"gap\">Gap study</h2>\n" << gapSummaryHtml(gap);
  h << "<h3>The intensity gap per pair</h3>\n";
  fig("pairs-ratio" + pics.ext, "Ray-traced power over the ideal (sum) model's after the best common gain of each position, per "
                                "pair over the middle layer of the sweep: grey where the ideal model holds, red where the object "
                                "returns more light than it predicts, blue less (pairs.csv's ratio_sum).");
  fig("pairs-exponent" + pics.ext, "ln P against ln s over the sweep, per pair: the fitted range-sum exponent k of P ~ s^-k (red) "
                                   "and the ideal model's k = 2 (dashed).");
  h << "<h3>Position errors</h3>\n";
  for (const auto& f : pics.gapImages) {
    fig(f + pics.ext, f == "gap-map"    ? "Position error of each method over the middle layer of the gap sweep (ray-traced input, sum model)."
                      : f == "gap-hist" ? "Histograms of the position error."
                      : f == "gap-bias" ? "Bias: estimate minus truth in the xy plane, true length."
                      : f == "gap-cdf"  ? "Cumulative position error of every method under both ideal models (sum solid, product "
                                          "dashed) and of the calibrated localiser: the fraction of all positions within an error; "
                                          "failures never count."
                                        : "Estimate minus truth at every position in top and side views, exaggerated per method "
                                          "(the scale in each panel's title).");
  }
  h << "<h2 id=\"precision\">Precision</h2>\n" << pics.precision;
  fig("crlb" + pics.ext, pics.precisionCaption);
  h << "<h2 id=\"layout\">Layout</h2>\n";
  fig("layout" + pics.ext, "Sensors, their triangles and circumcentres, and the intersection curves through the first sweep position "
                    "projected on the sensor plane (000 Fig. 6, 10).");
  h << "<script>\n// Marks the page with its image count and how many failed to load (tests read these).\n"
       "window.addEventListener('load', function () {\n  var n = 0, bad = 0;\n"
       "  for (var i = 0; i < document.images.length; ++i) { ++n; var im = document.images[i];\n"
       "    if (!im.complete || im.naturalWidth === 0) ++bad; }\n"
       "  document.body.setAttribute('data-images', String(n));\n  document.body.setAttribute('data-missing-images', String(bad));\n"
       "});\n</script>\n</body>\n</html>\n";
  return h.str();
}

}  // namespace

namespace {

// The last `n` bytes of a file (a log's tail for an error message).
std::string tailOf(const fs::path& p, std::size_t n) {
  std::ifstream in(p, std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return all.size() > n ? all.substr(all.size() - n) : all;
}

// Prints `html` to `pdf` with headless Chromium ($GLINT_CHROMIUM, else chromium or
// chromium-browser on the PATH): the page's print style starts every section on a new page.
// Chromium writes a temporary beside `pdf`, renamed only when it is a PDF; std::runtime_error
// naming `pdf` and the reason (no Chromium, its exit status and log, a timeout) otherwise.
void printPdf(const fs::path& html, const fs::path& pdf) {
  char tmpl[] = "/tmp/glint-chromium-XXXXXX";
  if (!::mkdtemp(tmpl)) throw std::runtime_error(pdf.string() + ": cannot make a temporary folder for Chromium");
  const fs::path work(tmpl), log = work / "chromium.log", part = pdf.string() + ".partial";
  struct Cleanup {
    fs::path work, part;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(work, ec), fs::remove(part, ec);
    }
  } cleanup{work, part};
  std::vector<std::string> exes;
  if (const char* e = std::getenv("GLINT_CHROMIUM"); e && *e) exes = {e};
  else exes = {"chromium", "chromium-browser"};
  const std::vector<std::string> flags = {"--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
                                          "--disable-background-networking", "--disable-component-update", "--disable-sync",
                                          "--allow-file-access-from-files", "--no-pdf-header-footer", "--virtual-time-budget=15000",
                                          "--user-data-dir=" + (work / "profile").string(), "--print-to-pdf=" + part.string(),
                                          "file://" + fs::absolute(html).string()};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  posix_spawnattr_setflags(&at, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&at, 0);
  pid_t pid = -1;
  int err = ENOENT;
  std::string exe;
  for (const auto& e : exes) {
    std::vector<std::string> args{e};
    args.insert(args.end(), flags.begin(), flags.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    err = posix_spawnp(&pid, e.c_str(), &fa, &at, argv.data(), environ);
    if (err == 0) {
      exe = e;
      break;
    }
  }
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&at);
  if (err) throw std::runtime_error(pdf.string() + ": cannot start headless Chromium (" + exes.front() + ": " + std::strerror(err) +
                                    "; scripts/setup.sh installs Debian's chromium, GLINT_CHROMIUM names another)");
  int status = 0;
  for (int waited = 0;; waited += 100) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (waited > 300000) {
      ::kill(-pid, SIGKILL), ::waitpid(pid, &status, 0);
      throw std::runtime_error(pdf.string() + ": headless Chromium did not finish in 300 s");
    }
    ::usleep(100000);
  }
  std::ifstream in(part, std::ios::binary);
  char magic[5] = {};
  in.read(magic, 5);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || std::string(magic, 5) != "%PDF-")
    throw std::runtime_error(pdf.string() + ": " + exe + " did not print the report (exit status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                             "); its log ends: " + tailOf(log, 400));
  std::error_code ec;
  fs::rename(part, pdf, ec);
  if (ec) throw std::runtime_error(pdf.string() + ": cannot publish the PDF: " + ec.message());
}

}  // namespace

ReportSummary writeReport(const scenes::SceneDesc& d, const std::string& folder, const ReportOptions& o) {
  if (o.figures == render::PlotFormat::Pdf) throw InputError("--figures pdf: a web page cannot show PDF images (use png or svg)");
  const fs::path dir(folder);
  const OutputFolder out(folder, "--out");
  ReportSummary sum;

  // 1. The gap study: reuse or run.
  const fs::path gapDir = dir / "gap";
  GapResult gap;
  FileSet files;  // the gap study (when run), the page and its pictures, published together
  if (!o.rerun && reusable(d, gapDir)) {
    gap = readGapFiles(gapDir.string());
    sum.reusedGap = true;
  } else {
    GapOptions go;
    go.threads = o.threads;
    go.progress = o.progress;
    go.journal = (gapDir / "gap.journal").string();
    go.outputFolder = gapDir.string();
    createFolder(gapDir.string(), "--out");
    gap = runGap(d, go);
    addGapFiles(files, d, gap, gapDir.string());
  }

  // 2. Pictures.
  const GapPairs pairs = sum.reusedGap ? readGapPairs(gapDir.string()) : gapPairsOf(d, gap);
  const Pictures pics = writePictures(d, gap, pairs, dir, o, files);

  const std::string page = reportPage(d, gap, pairs, pics, sum);
  sum.html = (dir / "report.html").string();
  files.write(sum.html, page);
  const fs::path pdf = dir / "report.pdf";
  std::error_code ec;
  fs::remove(pdf, ec);  // a PDF of an earlier page; the new one is printed from the page published now
  files.commit();
  if (o.pdf) {
    printPdf(sum.html, pdf);
    sum.pdf = pdf.string();
  }
  if (!sum.reusedGap) {
    std::error_code ec;
    fs::remove(gap.journal, ec);  // the gap study's files are in place
  }
  return sum;
}

}  // namespace glint::studies
