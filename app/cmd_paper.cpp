// glint paper table1 | fig5 | fig8 | fig10 | fig11 | hanebeck | ebrahimian: the papers' own
// numbers recomputed from their equations (studies/paper.h).
#include <filesystem>
#include <iostream>

#include "cli.h"
#include "commands.h"
#include "glint/studies/files.h"
#include "glint/studies/paper.h"

namespace glint::app {

namespace {
int emit(const studies::PaperOutput& p, const std::string& outDir) {
  if (!outDir.empty()) studies::createFolder(outDir, "--out");
  studies::FileSet files;
  for (const auto& [path, bytes] : p.files) files.write(path, bytes);
  files.commit();
  std::cout << p.text;
  return kExitOk;
}
}  // namespace

Action addPaper(CLI::App& app) {
  auto* cmd = app.add_subcommand("paper", "Recompute the papers' own numbers");
  cmd->require_subcommand(1);
  struct Opts {
    std::string out, plot, material = "lambert";
    std::uint64_t seed = 1;
    int trials = 10000, restarts = 6, grid = 48, ny = 41, nz = 27, threads = 0;
    std::int64_t samples = 20000;
    bool exact = false, quiet = false;
  };
  auto o = std::make_shared<Opts>();
  auto* t1 = cmd->add_subcommand("table1", "000 Table I: theta, gamma, d1, d2 of the four triangles");
  auto* f5 = cmd->add_subcommand("fig5", "000 Fig. 5: admissible r-intervals and F5'");
  auto* f8 = cmd->add_subcommand("fig8", "000 Fig. 8: admissible counts and the two 2-D histograms (NPY)");
  f8->add_option("--out", o->out, "Folder for fig8_grid.npy, fig8_normal.npy, fig8.json");
  f8->add_option("--seed", o->seed, "Seed of the normal draws")->capture_default_str();
  f8->add_option("--plot", o->plot, "Also draw the two histograms with first-order bounds into this PNG");
  f8->add_flag("--exact", o->exact, "Centre on the exact range sums of F5 instead of the printed (13.340, 10.681, 10.905)");
  auto* hb = cmd->add_subcommand("hanebeck", "001 Section 4: unweighted vs weighted RMS error and the fraction inside Omega");
  hb->add_option("--trials", o->trials, "Trials per noise level")->capture_default_str()->check(above(0));
  hb->add_option("--seed", o->seed, "Seed")->capture_default_str();
  auto* f10 = cmd->add_subcommand("fig10", "000 Fig. 10: circumcentres, curve angles and the CRLB of three layouts at (4, 3.5, 2)");
  f10->add_option("--out", o->out, "Folder for fig10.json");
  f10->add_option("--plot", o->plot, "Also draw the three layouts (sensors, triangles, centres, projected curves) into this PNG");
  auto* f11 = cmd->add_subcommand("fig11", "000 Fig. 11 redone: iso-intensity curves of eq. 1 and of a ray-traced cosine setup with a disc");
  f11->add_option("--plot", o->plot, "The PNG file to write")->required();
  f11->add_option("--ny", o->ny, "Positions across (y in [-3, 3] cm)")->capture_default_str()->check(CLI::Range(3, 1000));
  f11->add_option("--nz", o->nz, "Positions up (z in [0.25, 4] cm)")->capture_default_str()->check(CLI::Range(3, 1000));
  f11->add_option("--samples", o->samples, "Samples per position and emitter")->capture_default_str()->check(CLI::Range(100, 100000000));
  f11->add_option("--material", o->material, "The disc: lambert, mirror or phong")->capture_default_str()->check(CLI::IsMember({"lambert", "mirror", "phong"}));
  addThreads(*f11, o->threads);
  addQuiet(*f11, o->quiet);
  auto* eb = cmd->add_subcommand("ebrahimian", "004 Section III: the optimiser places three receivers to minimise the worst uncertainty area");
  eb->add_option("--grid", o->grid, "N: interior points at steps of 1/N of the edges")->capture_default_str()->check(CLI::Range(4, 1000));
  eb->add_option("--seed", o->seed, "Seed of the random starts")->capture_default_str();
  eb->add_option("--restarts", o->restarts, "Random starts")->capture_default_str()->check(atLeast(0));
  footer(*cmd, "glint paper table1", "docs/localizers.md and docs/layout.md");
  for (auto* c : {t1, f5, f8, hb}) footer(*c, "glint paper " + c->get_name(), "docs/localizers.md");
  footer(*f10, "glint paper fig10 --plot fig10.png", "docs/layout.md");
  footer(*f11, "glint paper fig11 --plot fig11.png --material mirror", "docs/pictures.md");
  footer(*eb, "glint paper ebrahimian --restarts 2", "docs/layout.md");
  return [o, t1, f5, f8, hb, f10, f11, eb]() {
    if (f11->parsed())
      return emit(studies::paperFig11(o->plot, o->ny, o->nz, o->samples, o->material, o->threads, progressBar(o->quiet)), "");
    if (f10->parsed()) return emit(studies::paperFig10(o->out, o->plot), o->out);
    if (eb->parsed()) return emit(studies::paperEbrahimian(o->seed, o->restarts, o->grid), "");
    if (hb->parsed()) return emit(studies::paperHanebeck(o->trials, o->seed), "");
    if (t1->parsed()) return emit(studies::paperTable1(), "");
    if (f5->parsed()) return emit(studies::paperFig5(), "");
    if (f8->parsed()) return emit(studies::paperFig8(o->out, o->seed, !o->exact, o->plot), o->out);
    return kExitInput;
  };
}

}  // namespace glint::app
