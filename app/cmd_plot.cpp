// glint plot intensity SCENE --out FILE.png|.svg|.pdf [--pair E,R] [--slice z=V] [--grid N] [--size WxH]
// glint plot irradiance SCENE --out FILE.png|.svg|.pdf [--position I] [--res N] [--size WxH]
// glint plot crlb SCENE --out FILE.png|.svg|.pdf [--slice z=V] [--grid N] [--noise rel=X|abs=X|scene] [--gain unknown|known] [--model sum|product|MODEL.json]
// glint plot layout SCENE --out FILE.png|.svg|.pdf [--point x,y,z] [--size WxH]
// glint plot gap DIR [--out-dir DIR] [--format png|svg|pdf] [--input raytrace|ideal|noisy] [--model sum|product] [--units m|cm|mm]
// glint plot pairs DIR [--out-dir DIR] [--format png|svg|pdf] [--model sum|product] [--units m|cm|mm]
// Scientific plots (docs/pictures.md): render/plot.h draws, studies/pictures.h computes.
#include <filesystem>
#include <iostream>
#include <optional>

#include "cli.h"
#include "commands.h"
#include "glint/optics/error.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"
#include "glint/studies/gap.h"
#include "glint/studies/pictures.h"

namespace glint::app {

using namespace studies;

namespace {

std::pair<int, int> parseSize(const std::string& s) {
  const auto x = s.find('x');
  try {
    if (x == std::string::npos) throw std::invalid_argument("x");
    std::size_t a = 0, b = 0;
    const int w = std::stoi(s.substr(0, x), &a), h = std::stoi(s.substr(x + 1), &b);
    if (a != x || b != s.size() - x - 1 || w < 200 || h < 150 || w > 8192 || h > 8192) throw std::invalid_argument("x");
    return {w, h};
  } catch (const std::exception&) {
    throw InputError("--size " + s + ": expected WIDTHxHEIGHT, 200x150 to 8192x8192");
  }
}

scenes::LengthUnit parseUnit(const std::string& s) {
  if (const auto u = scenes::parseLengthUnit(s)) return *u;
  throw InputError("--units " + s + ": expected m, cm or mm");
}

// The slice of --slice (default: z at the middle of the gap sweep) with n cells per side.
Slice sliceOf(const scenes::SceneDesc& d, const std::string& text, int n) {
  Slice s = defaultSlice(d);
  if (!text.empty()) {
    const auto p = parseSlice(text, d.units);
    if (!p) throw InputError("--slice " + text + ": expected x=V, y=V or z=V");
    s = *p;
  }
  s.n = n;
  return s;
}

}  // namespace

Action addPlot(CLI::App& app) {
  auto* cmd = app.add_subcommand("plot", "Plots for reports: intensity and irradiance maps, layouts, gap maps");
  cmd->require_subcommand(1);
  struct Opts {
    SceneArgs scene;
    std::string noise = "rel=0.01", gain, crlbModel = "sum";
    std::string out, pair, slice, size = "1400x1050", point, dir, outDir, input = "raytrace", model = "sum", units, format = "png";
    int grid = 41, res = 64, threads = 0;
    std::size_t position = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* in = cmd->add_subcommand("intensity", "A pair's power over a plane slice, log colour scale, sensors marked");
  auto* ir = cmd->add_subcommand("irradiance", "The ray tracer's sensor-plane irradiance maps, one panel per emitter");
  auto* cr = cmd->add_subcommand("crlb", "Cramer-Rao bound and GDOP over a plane slice, sensors marked");
  auto* la = cmd->add_subcommand("layout", "Sensors, triangles, circumcentres and projected intersection curves (000 Fig. 6, 10)");
  auto* pa = cmd->add_subcommand("pairs", "pairs-ratio and pairs-exponent: the intensity gap per pair from a gap folder's pairs.csv");
  auto* ga = cmd->add_subcommand("gap", "gap-map, gap-hist and gap-bias (.png, .svg or .pdf) from a glint gap folder");
  for (auto* c : {in, ir, la, cr}) {
    o->scene.add(*c);
    c->add_option("--out", o->out, "The file to write: .png, .svg or .pdf (the extension picks the format)")->required();
    c->add_option("--size", o->size, "WIDTHxHEIGHT (default 1400x1050; crlb 1800x820)");
  }
  in->add_option("--pair", o->pair, "EMITTER,RECEIVER sensor names (default: the first two, or the first measured pair)");
  for (auto* c : {in, cr}) {
    c->add_option("--slice", o->slice, "x=V, y=V or z=V in scene units (default: z at the middle of the gap sweep)");
    c->add_option("--grid", o->grid, "Cells per side (default 41)")->check(CLI::Range(2, 1000));
  }
  cr->add_option("--noise", o->noise,
                 "Gaussian noise on the powers: rel=X (sigma = X P, default rel=0.01), abs=X (W), or scene (the scene's [noise])");
  cr->add_option("--gain", o->gain, "unknown or known (default unknown, or known for a model calibrated with --gain known)");
  cr->add_option("--model", o->crlbModel, "sum (default), product, or a calibrated model file (glint calibrate)");
  for (auto* c : {in, ir}) addThreads(*c, o->threads);
  ir->add_option("--position", o->position, "Sweep position (default 0)")->check(atLeast(0));
  ir->add_option("--res", o->res, "Map resolution (default 64)")->check(CLI::Range(2, 1024));
  la->add_option("--point", o->point, "x,y,z in scene units: the curves' point (default: the first sweep position)");
  ga->add_option("DIR", o->dir, "A glint gap output folder (gap.csv)")->required();
  pa->add_option("DIR", o->dir, "A glint gap output folder (pairs.csv)")->required();
  for (auto* c : {ga, pa}) {
    c->add_option("--out,--out-dir", o->outDir, "Where the files go (default: DIR)");
    c->add_option("--format", o->format, "png (default), svg or pdf");
    c->add_option("--model", o->model, "sum (default) or product");
    c->add_option("--units", o->units, "Length unit of the axes: m, cm or mm (default: the scene's, from summary.json)");
  }
  ga->add_option("--input", o->input, "raytrace (default; ideal when absent), ideal or noisy");
  footer(*in, "glint plot intensity scenes/mouse4.toml --out p.png --pair F1,F2 --slice z=3", "docs/pictures.md");
  footer(*ir, "glint plot irradiance scenes/hand-left.toml --out e.png", "docs/pictures.md");
  footer(*cr, "glint plot crlb scenes/mouse4.toml --out crlb.pdf --noise rel=0.01", "docs/pictures.md");
  footer(*la, "glint plot layout scenes/mouse4.toml --out layout.png", "docs/pictures.md");
  footer(*ga, "glint plot gap out/gap --units mm", "docs/pictures.md");
  footer(*pa, "glint plot pairs out/gap --format svg", "docs/pictures.md");
  footer(*cmd, "glint plot layout scenes/mouse4.toml --out layout.png", "docs/pictures.md");
  return [o, in, ir, la, ga, pa, cr]() {
    if (ga->parsed() || pa->parsed()) {
      const std::string outDir = o->outDir.empty() ? o->dir : o->outDir;
      const auto u = o->units.empty() ? gapLengthUnit(o->dir) : parseUnit(o->units);
      const render::PlotFormat format = plotFormatNamed("--format", o->format);
      const auto figures = ga->parsed() ? gapPlots(readGapFiles(o->dir), o->input, o->model, scenes::toMetres(1.0, u), scenes::unitName(u))
                                        : pairPlots(readGapPairs(o->dir), o->model, scenes::toMetres(1.0, u), scenes::unitName(u));
      createFolder(outDir, "--out");
      FileSet files;  // the three figures, published together
      for (const auto& [stem, f] : figures) files.write(outDir + "/" + stem + plotExtension(format), f.encode(format));
      files.commit();
      for (const auto& [stem, f] : figures) std::cout << (ga->parsed() ? "plot gap: " : "plot pairs: ") << outDir << "/" << stem << plotExtension(format) << "\n";
      return kExitOk;
    }
    const render::PlotFormat format = plotFormatFor("--out", o->out);
    const scenes::SceneDesc d = o->scene.load();
    // Two panels side by side: the CRLB map's default is wider.
    const auto [w, h] = parseSize(cr->parsed() && cr->count("--size") == 0 ? "1800x820" : o->size);
    std::optional<render::Figure> fig;
    if (in->parsed()) {
      OverlayRequest r;
      if (d.sensors.size() < 2) r.receiver = 0;
      defaultPair(d, r);
      if (!o->pair.empty()) parsePair(d, o->pair, r);
      fig = intensityMapPlot(d, r.emitter, r.receiver, sliceOf(d, o->slice, o->grid), o->threads, w, h);
    } else if (ir->parsed()) {
      if (d.simulation.model != scenes::SimulationModel::Raytrace)
        throw InputError(d.path + ": simulation.model: irradiance maps need \"raytrace\" (use --set simulation.model=raytrace)");
      studies::checkSweepIndex("--position", o->position, d);
      fig = irradianceMapPlot(d, o->position, o->res, o->threads, w, h);
    } else if (cr->parsed()) {
      std::optional<localizer::CalibratedModel> cal;
      const CrlbOptions co = crlbOptionsFor(d, o->noise, o->gain, o->crlbModel, cal);
      if (const std::string w = crlbGainWarning(d, co); !w.empty()) std::cerr << "warning: plot crlb: " << w << "\n";
      if (cal)
        if (const std::string w = studies::modelSceneWarning(*cal, d, o->crlbModel); !w.empty()) std::cerr << "warning: plot crlb: " << w << "\n";
      std::vector<std::string> warnings;
      fig = crlbMapPlot(d, sliceOf(d, o->slice, o->grid), co, w, h, &warnings);
      for (const std::string& x : warnings) std::cerr << "warning: plot crlb: " << x << "\n";
    } else if (la->parsed()) {
      const Vec3 p = o->point.empty() ? d.positions.at(0) : parsePoint("--point", o->point, d.units);
      fig = layoutPlot({layoutPanelOf(d, p, d.path)}, scenes::toMetres(1.0, d.units), scenes::unitName(d.units), w, h);
    }
    writeFileAtomically(o->out, fig->encode(format));
    std::cout << "plot: " << o->out << " (" << fig->width() << "x" << fig->height() << ")\n";
    return kExitOk;
  };
}

}  // namespace glint::app
