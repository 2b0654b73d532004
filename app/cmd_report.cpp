// glint report SCENE --out DIR [--set K=V ...] [--width W] [--threads T] [--rerun]
// An HTML report of one scene (issue 6): the scene in words and as snapshots, intensity maps,
// the gap study's tables and maps, the layout plot. DIR/report.html and every image beside
// it; no external links. The gap study lives in DIR/gap and is reused when its summary.json
// belongs to the same scene file (sha256) and overrides; --rerun forces a new one.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "pictures.h"
#include "glint/optics/error.h"
#include "glint/scenes/build.h"

namespace glint::app {

namespace {

namespace fs = std::filesystem;

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string fmt(double v, const char* f = "%.4g") {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// The gap study's summary.md as HTML: its tables become <table>, `code` spans <code>,
// headings <h3>, the rest paragraphs.
std::string markdownToHtml(const std::string& md) {
  std::istringstream in(md);
  std::string line, out, para;
  bool inTable = false, header = true;
  auto inline_ = [](const std::string& s) {
    std::string e = esc(s), o;
    bool code = false;
    for (char c : e) {
      if (c == '`') {
        o += code ? "</code>" : "<code>";
        code = !code;
      } else {
        o += c;
      }
    }
    if (code) o += "</code>";
    return o;
  };
  auto flush = [&]() {
    if (!para.empty()) out += "<p>" + inline_(para) + "</p>\n", para.clear();
  };
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '|') {
      flush();
      std::vector<std::string> cells;
      std::string cur;
      for (std::size_t i = 1; i < line.size(); ++i) {
        if (line[i] == '|') cells.push_back(cur), cur.clear();
        else cur += line[i];
      }
      if (!cells.empty() && cells[0].find("---") != std::string::npos) continue;  // the rule row
      if (!inTable) out += "<table>\n", inTable = true, header = true;
      out += "<tr>";
      for (const auto& c : cells) out += (header ? "<th>" : "<td>") + inline_(c) + (header ? "</th>" : "</td>");
      out += "</tr>\n";
      header = false;
      continue;
    }
    if (inTable) out += "</table>\n", inTable = false;
    if (line.rfind("#", 0) == 0) {
      flush();
      const auto p = line.find_first_not_of("# ");
      out += "<h3>" + inline_(p == std::string::npos ? "" : line.substr(p)) + "</h3>\n";
    } else if (line.empty()) {
      flush();
    } else {
      para += (para.empty() ? "" : " ") + line;
    }
  }
  if (inTable) out += "</table>\n";
  flush();
  return out;
}

// Runs another glint command in-process (its own CLI11 parser), so `report` shares the
// command's flags, checks and outputs exactly.
int runCommand(Action (*add)(CLI::App&), const std::vector<std::string>& args) {
  CLI::App app{"glint"};
  Action a = add(app);
  std::vector<std::string> rev(args.rbegin(), args.rend());  // CLI11 takes a vector in reverse
  app.parse(rev);
  return a();
}

}  // namespace

Action addReport(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "An HTML report: snapshots, intensity maps, the gap study, layout (DIR/report.html)");
  struct Opts {
    SceneArgs scene;
    std::string out;
    int width = 1200, threads = 0;
    bool rerun = false;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--out", o->out, "The report folder")->required();
  cmd->add_option("--width", o->width, "Snapshot width in pixels (default 1200; height 3/4 of it)")->check(CLI::Range(200, 4000));
  cmd->add_option("--threads", o->threads, "Threads (0: all)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--rerun", o->rerun, "Run the gap study even when DIR/gap holds one of this scene");
  return [o]() {
    const scenes::SceneDesc d = o->scene.load();
    const fs::path dir(o->out);
    fs::create_directories(dir);
    const std::string sha = sha256File(d.path);
    const double unit = scenes::toMetres(1.0, d.units);
    const std::string un = scenes::unitName(d.units);

    // 1. The gap study: reuse or run.
    const fs::path gapDir = dir / "gap";
    bool reuse = false;
    if (!o->rerun && fs::exists(gapDir / "summary.json") && fs::exists(gapDir / "gap.csv") && fs::exists(gapDir / "summary.md")) {
      try {
        std::ifstream js((gapDir / "summary.json").string());
        const auto j = nlohmann::json::parse(js);
        reuse = j.value("scene_sha256", "") == sha && j.value("overrides", std::vector<std::string>{}) == d.overrides;
      } catch (const std::exception&) {
        reuse = false;
      }
    }
    if (reuse) {
      std::cout << "report: reusing the gap study in " << gapDir.string() << "\n";
    } else {
      std::vector<std::string> args{"gap", o->scene.scene, "--out", gapDir.string(), "--quiet", "--threads", std::to_string(o->threads)};
      for (const auto& s : o->scene.overrides) args.push_back("--set"), args.push_back(s);
      const int rc = runCommand(addGap, args);
      if (rc != kExitOk) return rc;
    }
    std::string summaryMd;
    {
      std::ifstream in((gapDir / "summary.md").string());
      std::stringstream ss;
      ss << in.rdbuf();
      summaryMd = ss.str();
    }

    // 2. Pictures.
    const scenes::ObjectGeometry g = scenes::buildObject(d);
    const Vec3 pos = d.positions.at(0);
    render::SnapshotOptions so;
    so.width = o->width, so.height = o->width * 3 / 4;
    writeImage((dir / "snapshot.png").string(), render::renderSnapshot(d, g, pos, so));
    OverlayRequest req;
    req.estimates = req.curves = req.spheroid = req.rays = true;
    const auto readings = readingsAt(d, 0, pos, o->threads);
    writeImage((dir / "snapshot-overlays.png").string(),
               render::renderSnapshot(d, g, pos, so, makeOverlays(d, g, 0, pos, readings, req)));
    scenes::SceneDesc dm = d;  // the intensity maps of a ray-traced scene: a coarser slice, fewer samples
    Slice s = defaultSlice(d);
    if (d.simulation.model == scenes::SimulationModel::Raytrace) {
      s.n = 17;
      dm.simulation.samples = std::min<std::int64_t>(d.simulation.samples, 10000);
    }
    writeImage((dir / "intensity-cross.png").string(), intensityMapPlot(dm, 0, int(std::min<std::size_t>(1, d.sensors.size() - 1)), s, o->threads, 1200, 900));
    writeImage((dir / "intensity-self.png").string(), intensityMapPlot(dm, 0, 0, s, o->threads, 1200, 900));
    const bool traced = d.simulation.model == scenes::SimulationModel::Raytrace;
    if (traced) writeImage((dir / "irradiance.png").string(), irradianceMapPlot(d, 0, 48, o->threads, 1400, 800));
    const auto gapImages = gapPlots(gapDir.string(), dir.string(), "raytrace", "sum", unit, un);
    writeImage((dir / "layout.png").string(), layoutPlot({layoutPanelOf(d, pos, "sensor layout")}, unit, un, 1000, 900));

    // 3. The page.
    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>glint report: " << esc(d.path)
      << "</title>\n<style>\nbody{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;color:#222}\n"
         "img{max-width:100%;border:1px solid #ccc;margin:0.5em 0}\ntable{border-collapse:collapse;margin:1em 0;font-size:0.9em}\n"
         "td,th{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right}\nth{background:#eee}\n"
         "td:nth-child(-n+3){text-align:left}\ncode{background:#f3f3f3;padding:0 0.2em}\nfigcaption{font-size:0.9em;color:#555}\n"
         "</style>\n</head>\n<body>\n";
    h << "<h1>glint report: " << esc(d.path) << "</h1>\n";
    h << "<p>glint " << esc(glintVersion()) << ", scene sha256 <code>" << sha << "</code>";
    for (const auto& ov : d.overrides) h << ", <code>--set " << esc(ov) << "</code>";
    h << ".</p>\n";
    // The scene in words.
    h << "<p>Contents: <a href=\"#scene\">scene</a> · <a href=\"#snapshots\">snapshots</a> · <a href=\"#intensity\">intensity maps</a> · "
         "<a href=\"#gap\">gap study</a> · <a href=\"#layout\">layout</a></p>\n";
    h << "<h2 id=\"scene\">Scene</h2>\n<p>" << d.sensors.size() << " sensors in the plane (lengths in " << un << "); the object is a "
      << scenes::shapeName(d.object.shape);
    if (d.object.shape == scenes::ShapeKind::Mesh) h << " (" << esc(d.object.mesh) << ")";
    else h << " of radius " << fmt(d.object.radius_m / unit) << " " << un;
    h << " with a " << scenes::materialName(d.material.model) << " surface (reflectance " << fmt(d.material.reflectance) << ")";
    h << "; " << d.positions.size() << " sweep position" << (d.positions.size() == 1 ? "" : "s") << ", the first at ("
      << fmt(pos.x() / unit) << ", " << fmt(pos.y() / unit) << ", " << fmt(pos.z() / unit) << ") " << un << ". Simulation: "
      << scenes::simulationModelName(d.simulation.model) << ", " << d.simulation.samples << " samples per emitter, "
      << d.simulation.maxBounces << " bounces, seed " << d.simulation.seed << ". The gap study has "
      << d.gapSweep().size() << " positions.";
    if (d.board) h << " A " << fmt(d.board->width_m / unit) << " x " << fmt(d.board->height_m / unit) << " " << un << " board (" << scenes::materialName(d.board->material.model) << ").";
    if (d.cover) h << " An IR window of index " << fmt(d.cover->index) << ", " << fmt(d.cover->thickness_m / unit) << " " << un << " thick.";
    h << "</p>\n<table>\n<tr><th>sensor</th><th>position (" << un << ")</th><th>emitter I0 (W/sr)</th><th>m</th><th>cutoff (deg)</th>"
         "<th>receiver area (m^2)</th><th>n</th><th>responsivity (A/W)</th></tr>\n";
    for (const auto& sd : d.sensors) {
      const Vec3 p = sd.position_m / unit;
      h << "<tr><td>" << esc(sd.name) << "</td><td>(" << fmt(p.x()) << ", " << fmt(p.y()) << ", " << fmt(p.z()) << ")</td><td>"
        << fmt(sd.emitter.intensity_W_sr()) << "</td><td>" << fmt(sd.emitter.exponent()) << "</td><td>"
        << fmt(radToDeg(sd.emitter.cutoff_rad())) << "</td><td>" << fmt(sd.receiver.area_m2()) << "</td><td>"
        << fmt(sd.receiver.exponent()) << "</td><td>" << fmt(sd.receiver.responsivity_A_W()) << "</td></tr>\n";
    }
    h << "</table>\n";
    auto fig = [&](const std::string& file, const std::string& caption) {
      h << "<figure><img src=\"" << esc(file) << "\" alt=\"" << esc(caption) << "\"><figcaption>" << esc(caption)
        << "</figcaption></figure>\n";
    };
    h << "<h2 id=\"snapshots\">Snapshots</h2>\n";
    fig("snapshot.png", "The scene at sweep position 0: emitters (red discs) and receivers (blue squares), the emitters' cos^m "
                        "lobes, the object.");
    fig("snapshot-overlays.png", "With overlays: ray paths coloured by carried power, the iso-intensity spheroid of pair " +
                                     d.sensors[0].name + " -> " + d.sensors[std::min<std::size_t>(1, d.sensors.size() - 1)].name +
                                     ", the intersection curves of the sensor triangles, the truth (black) and each method's estimate.");
    h << "<h2 id=\"intensity\">Intensity maps</h2>\n";
    const std::string note = traced ? " (ray-traced with " + std::to_string(dm.simulation.samples) + " samples per emitter on a " +
                                          std::to_string(s.n) + " x " + std::to_string(s.n) + " slice)"
                                    : "";
    fig("intensity-cross.png", "Power of the first cross pair over a slice of the sweep, log colour scale" + note + ".");
    fig("intensity-self.png", "Power of the first sensor's self pair over the same slice" + note + ".");
    if (traced) fig("irradiance.png", "The ray tracer's reflected irradiance on the sensor plane, one panel per emitter.");
    h << "<h2 id=\"gap\">Gap study</h2>\n" << markdownToHtml(summaryMd);
    for (const auto& f : gapImages) {
      fig(f, f == "gap-map.png"    ? "Position error of each method over the middle layer of the gap sweep (ray-traced input, sum model)."
             : f == "gap-hist.png" ? "Histograms of the position error."
                                   : "Bias: estimate minus truth in the xy plane, true length.");
    }
    h << "<h2 id=\"layout\">Layout</h2>\n";
    fig("layout.png", "Sensors, their triangles and circumcentres, and the intersection curves through the first sweep position "
                      "projected on the sensor plane (000 Fig. 6, 10).");
    h << "<script>\n// Marks the page with its image count and how many failed to load (tests read these).\n"
         "window.addEventListener('load', function () {\n  var n = 0, bad = 0;\n"
         "  for (var i = 0; i < document.images.length; ++i) { ++n; var im = document.images[i];\n"
         "    if (!im.complete || im.naturalWidth === 0) ++bad; }\n"
         "  document.body.setAttribute('data-images', String(n));\n  document.body.setAttribute('data-missing-images', String(bad));\n"
         "});\n</script>\n</body>\n</html>\n";
    const std::string html = h.str();
    writeFileAtomically((dir / "report.html").string(), [&](std::FILE* f) { std::fputs(html.c_str(), f); });
    std::cout << "report: " << (dir / "report.html").string() << "\n";
    return kExitOk;
  };
}

}  // namespace glint::app
