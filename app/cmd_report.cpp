// glint report SCENE --out DIR [--set K=V ...] [--width W] [--threads T] [--rerun] [--quiet]
// An HTML report of one scene (docs/pictures.md): studies/report.h.
#include <iostream>

#include "cli.h"
#include "commands.h"
#include "glint/studies/pictures.h"
#include "glint/studies/report.h"

namespace glint::app {

Action addReport(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "An HTML report: snapshots, intensity maps, the gap study, layout (DIR/report.html)");
  struct Opts {
    SceneArgs scene;
    std::string out, figures = "png";
    studies::ReportOptions report;
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--out", o->out, "The report folder")->required();
  cmd->add_option("--width", o->report.width, "Snapshot width in pixels (default 1200; height 3/4 of it)")->check(CLI::Range(200, 4000));
  cmd->add_option("--figures", o->figures, "The plots' format: png (default) or svg; snapshots stay PNG");
  cmd->add_flag("--pdf", o->report.pdf, "Also print the report to DIR/report.pdf with headless Chromium (a page per section)");
  addThreads(*cmd, o->report.threads);
  cmd->add_flag("--rerun", o->report.rerun, "Run the gap study even when DIR/gap holds one of this scene");
  addQuiet(*cmd, o->quiet);
  footer(*cmd, "glint report scenes/mouse4.toml --out out/report", "docs/pictures.md");
  return [o]() {
    o->report.figures = studies::plotFormatNamed("--figures", o->figures);
    const scenes::SceneDesc d = o->scene.load();
    printSceneWarnings(d);
    o->report.progress = progressBar(o->quiet);
    const studies::ReportSummary s = studies::writeReport(d, o->out, o->report);
    if (s.reusedGap) std::cout << "report: reusing the gap study in " << o->out << "/gap\n";
    std::cout << "report: " << s.html << " (" << s.images << " images)\n";
    if (!s.pdf.empty()) std::cout << "report: " << s.pdf << "\n";
    return kExitOk;
  };
}

}  // namespace glint::app
