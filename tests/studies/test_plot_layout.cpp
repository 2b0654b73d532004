// The layout of every plot type (studies/pictures.h): no two text boxes intersect and every
// string lies inside its figure (render::Figure::textBoxes), on co-located and separate-part
// scenes, with a few and with many methods and pairs.
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "glint/scenes/scene_parser.h"
#include "glint/studies/calibrate.h"
#include "glint/studies/gap.h"
#include "glint/studies/paper.h"
#include "glint/studies/pictures.h"

using namespace glint;

namespace {

std::string src(const std::string& rel) { return std::string(GLINT_SOURCE_DIR) + "/" + rel; }

// "a" and "b" overlap by more than 0.5 px in both directions.
bool overlap(const render::Figure::TextBox& a, const render::Figure::TextBox& b) {
  return std::min(a.x1, b.x1) - std::max(a.x0, b.x0) > 0.5 && std::min(a.y1, b.y1) - std::max(a.y0, b.y0) > 0.5;
}

// Every overlapping pair and every string outside the figure, one per line (empty: clean).
std::string layoutProblems(const render::Figure& f) {
  const auto boxes = f.textBoxes();
  std::ostringstream out;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const auto& a = boxes[i];
    if (a.x0 < -0.5 || a.y0 < -0.5 || a.x1 > f.width() + 0.5 || a.y1 > f.height() + 0.5)
      out << "outside: \"" << a.text << "\" [" << a.x0 << ", " << a.x1 << "] x [" << a.y0 << ", " << a.y1 << "]\n";
    for (std::size_t j = i + 1; j < boxes.size(); ++j)
      if (overlap(a, boxes[j]))
        out << "overlap: \"" << a.text << "\" and \"" << boxes[j].text << "\" at (" << a.x0 << ", " << a.y0 << ") and (" << boxes[j].x0 << ", " << boxes[j].y0 << ")\n";
  }
  return out.str();
}

scenes::SceneDesc scene(const std::string& rel, std::vector<std::string> overrides = {}) {
  return scenes::parseSceneFile(src(rel), overrides);
}

}  // namespace

TEST(PlotLayout, TheCheckFindsOverlapsAndTextOutside) {
  render::Figure f(300, 200);
  auto& a = f.axes(0, 0, 1, 1);
  a.limits(0, 1, 0, 1);
  a.text(0.5, 0.5, "label");
  a.text(0.52, 0.5, "label");
  a.text(1.3, 0.5, "far away");
  const std::string p = layoutProblems(f);
  EXPECT_NE(p.find("overlap: \"label\" and \"label\""), std::string::npos) << p;
  EXPECT_NE(p.find("outside: \"far away\""), std::string::npos) << p;
}

TEST(PlotLayout, IntensityCrlbAndLayoutPlots) {
  for (const char* rel : {"scenes/mouse4.toml", "scenes/tri-1pd.toml", "scenes/1led-4pd.toml"}) {
    const scenes::SceneDesc d = scene(rel);
    studies::Slice s = studies::defaultSlice(d);
    s.n = 7;
    const std::size_t n = d.sensors.size();
    std::size_t e = 0, r = 0;
    for (std::size_t k = 0; k < n * n; ++k)
      if (d.measured(k / n, k % n)) e = k / n, r = k % n;
    for (const auto& [w, h] : {std::pair{1400, 1050}, std::pair{800, 600}}) {
      EXPECT_EQ(layoutProblems(studies::intensityMapPlot(d, int(e), int(r), s, 1, w, h)), "") << rel << " intensity " << w;
      EXPECT_EQ(layoutProblems(studies::layoutPlot({studies::layoutPanelOf(d, d.positions.at(0), rel)}, 0.01, "cm", w, h)), "")
          << rel << " layout " << w;
    }
    studies::CrlbOptions o;
    o.noise.rel = 0.01;
    o.gain = d.simulation.gain;
    o.gainUnknown = false;
    EXPECT_EQ(layoutProblems(studies::crlbMapPlot(d, s, o, 1800, 820)), "") << rel << " crlb";
    // Side views: tri-1pd's L2 and L3 (x = -1 cm) project onto one point of a y slice, and
    // 1led-4pd's photodiodes pairwise onto points of either; their names share a label.
    for (const char axis : {'x', 'y'}) {
      studies::Slice side = s;
      side.axis = axis, side.level = 0.05;
      EXPECT_EQ(layoutProblems(studies::crlbMapPlot(d, side, o, 1800, 820)), "") << rel << " crlb " << axis;
      EXPECT_EQ(layoutProblems(studies::intensityMapPlot(d, int(e), int(r), side, 1, 1400, 1050)), "") << rel << " intensity " << axis;
    }
  }
  const scenes::SceneDesc tri = scene("scenes/tri-1pd.toml");
  studies::Slice side{'y', 0.05, 7, std::nullopt};
  const auto boxes = studies::crlbMapPlot(tri, side, {}, 1800, 820).textBoxes();
  EXPECT_EQ(std::count_if(boxes.begin(), boxes.end(), [](const auto& b) { return b.text == "  L2, L3"; }), 2) << "one per panel";
  // tri-1pd with the gain unknown: 3 pairs for 4 unknowns, no bound anywhere; the panel says so.
  studies::CrlbOptions unknown;
  unknown.noise.rel = 0.01;
  std::vector<std::string> warnings;
  for (const auto& [w, h] : {std::pair{1800, 820}, std::pair{800, 600}}) {
    warnings.clear();
    const render::Figure f = studies::crlbMapPlot(tri, studies::defaultSlice(tri), unknown, w, h, &warnings);
    EXPECT_EQ(layoutProblems(f), "") << w;
    const auto t = f.textBoxes();
    EXPECT_TRUE(std::any_of(t.begin(), t.end(), [](const auto& b) { return b.text == "Cramer-Rao bound: all singular"; })) << w;
  }
  EXPECT_EQ(warnings, (std::vector<std::string>{
                          "the Cramer-Rao bound is missing at every cell of the slice: singular Fisher matrix: 3 pairs for 4 unknowns"}));
  warnings.clear();
  studies::crlbMapPlot(scene("scenes/mouse4.toml"), studies::defaultSlice(scene("scenes/mouse4.toml")), unknown, 800, 600, &warnings);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
}

TEST(PlotLayout, IrradianceMaps) {
  for (const char* rel : {"scenes/mouse4-lambert.toml", "scenes/tri-1pd.toml"}) {
    const scenes::SceneDesc d = scene(rel, {"simulation.model=\"raytrace\"", "simulation.samples=300"});
    EXPECT_EQ(layoutProblems(studies::irradianceMapPlot(d, 0, 8, 1, 1400, 800)), "") << rel;
  }
}

TEST(PlotLayout, GapAndPairFigures) {
  // mouse4: 6 methods (two rows of panels), 16 pairs; tri-1pd: 3 measured pairs.
  for (const char* rel : {"scenes/mouse4.toml", "scenes/tri-1pd.toml"}) {
    const scenes::SceneDesc d =
        scene(rel, {"gap.grid={ min = [3.0, 3.0, 3.0], max = [6.0, 6.0, 4.0], steps = [3, 3, 2] }"});
    const studies::GapResult g = studies::runGap(d, {});
    for (const auto& [name, f] : studies::gapPlots(g, "raytrace", "sum", 0.01, "cm"))
      EXPECT_EQ(layoutProblems(f), "") << rel << " " << name;
    for (const auto& [name, f] : studies::pairPlots(studies::gapPairsOf(d, g), "sum", 0.01, "cm"))
      EXPECT_EQ(layoutProblems(f), "") << rel << " " << name;
  }
}

TEST(PlotLayout, PaperFigures) {
  const auto check = [](const studies::PaperOutput& o, const char* what) {
    ASSERT_EQ(o.figures.size(), 1u) << what;
    EXPECT_EQ(layoutProblems(o.figures[0]), "") << what;
  };
  check(studies::paperFig8("", 1, true, "fig8.svg"), "fig8");
  check(studies::paperFig10("", "fig10.pdf"), "fig10");
  check(studies::paperFig11("fig11.png", 5, 4, 200, "lambert", 1, {}), "fig11");
}

TEST(PlotLayout, GapFiguresWithTheCalibratedPanel) {
  // Six methods and the calibrated localiser: three rows of panels; the calibrated one is drawn.
  const scenes::SceneDesc d = scene("scenes/mouse4.toml", {"gap.grid={ min = [3.0, 3.0, 3.0], max = [6.0, 6.0, 4.0], steps = [3, 3, 2] }"});
  studies::GapOptions o;
  o.calibrated = studies::runCalibration(d, {}).model;
  const studies::GapResult g = studies::runGap(d, o);
  for (const auto& [name, f] : studies::gapPlots(g, "raytrace", "sum", 0.01, "cm")) {
    EXPECT_EQ(layoutProblems(f), "") << name;
    const auto boxes = f.textBoxes();
    EXPECT_TRUE(std::any_of(boxes.begin(), boxes.end(), [](const auto& b) { return b.text.rfind("calibrated", 0) == 0; })) << name;
  }
}
