#pragma once
// An HTML report of one scene (docs/pictures.md): the scene in words and as snapshots,
// intensity maps, the gap study's tables and maps, the layout plot; DIR/report.html with
// every image beside it and no external links.
#include <string>

#include "glint/render/plot.h"
#include "glint/scenes/scene_desc.h"
#include "glint/studies/gap.h"
#include "glint/studies/sweep.h"

namespace glint::studies {

struct ReportOptions {
  int width = 1200;  // snapshot width in pixels (height 3/4 of it)
  int threads = 0;
  // The gap study lives in DIR/gap and is reused when its summary.json belongs to the same
  // scene bytes and overrides; rerun forces a new one.
  bool rerun = false;
  // The plots' format: PNG (default) or SVG (vector, text as text); a web page cannot show
  // PDF images, so writeReport refuses Pdf with an InputError.
  render::PlotFormat figures = render::PlotFormat::Png;
  // Also print the page to DIR/report.pdf with headless Chromium (every section on a new page).
  bool pdf = false;
  ProgressFn progress;
};

struct ReportSummary {
  std::string html;        // DIR/report.html
  bool reusedGap = false;  // DIR/gap held this scene's study
  std::size_t images = 0;
  std::string pdf;         // DIR/report.pdf when printed
};

ReportSummary writeReport(const scenes::SceneDesc& d, const std::string& dir, const ReportOptions& o);

// The gap study's summary as HTML (its table and the fitted law), from the result itself.
std::string gapSummaryHtml(const GapResult& r);

}  // namespace glint::studies
