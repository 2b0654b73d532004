// Plots (render/plot.h): the contour tracer against an analytic level set, tick choice, and
// that a figure is produced at its size and is not blank.
#include <gtest/gtest.h>

#include <cmath>

#include "glint/render/plot.h"

using namespace glint::render;

TEST(Plot, ContourOfAParaboloidIsTheCircle) {
  // f = x^2 + y^2 on [-1, 1]^2, level 0.25: the circle of radius 0.5. Linear interpolation on
  // a 101 x 101 grid of cell centres is exact to O(h^2) ~ 1e-4 in the radius.
  Grid2 g;
  g.nx = g.ny = 101;
  g.x0 = g.y0 = -1, g.x1 = g.y1 = 1;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) g.v.push_back(g.xc(i) * g.xc(i) + g.yc(j) * g.yc(j));
  const auto segs = contourSegments(g, 0.25);
  ASSERT_GT(segs.size(), 100u);
  double length = 0;
  for (const auto& s : segs) {
    EXPECT_NEAR(std::hypot(s.xa, s.ya), 0.5, 2e-3);
    EXPECT_NEAR(std::hypot(s.xb, s.yb), 0.5, 2e-3);
    length += std::hypot(s.xb - s.xa, s.yb - s.ya);
  }
  EXPECT_NEAR(length, 2 * M_PI * 0.5, 2e-3 * M_PI);
  // NaN cells are skipped, levels outside the range give nothing.
  EXPECT_TRUE(contourSegments(g, 5.0).empty());
  g.v[std::size_t(50 * 101 + 75)] = std::nan("");
  EXPECT_LT(contourSegments(g, 0.25).size(), segs.size());
}

TEST(Plot, SaddleCellsJoinByTheCentreValue) {
  // f = x y on the four corners (+-1): centre 0. Level 0.5 separates the two high corners.
  Grid2 g;
  g.nx = g.ny = 2;
  g.x0 = g.y0 = -2, g.x1 = g.y1 = 2;  // cell centres at +-1
  g.v = {1, -1, -1, 1};
  const auto segs = contourSegments(g, 0.5);
  ASSERT_EQ(segs.size(), 2u);
  // Each segment cuts off one high corner (1, 1) or (-1, -1): its ends lie on the edges next to it.
  for (const auto& s : segs) EXPECT_GT((s.xa + s.xb) * (s.ya + s.yb), 0);
}

TEST(Plot, NiceTicks) {
  const auto t = niceTicks(0, 1, 5);
  ASSERT_EQ(t.size(), 6u);
  EXPECT_NEAR(t[1], 0.2, 1e-12);
  const auto u = niceTicks(-3.7, 12.2, 6);
  for (std::size_t k = 1; k < u.size(); ++k) EXPECT_NEAR(u[k] - u[k - 1], 2.0, 1e-12);
  EXPECT_GE(u.front(), -3.7);
  EXPECT_LE(u.back(), 12.2);
  EXPECT_TRUE(niceTicks(1, 1).empty());
  // Ranges a few ulps wide (a log colour scale over powers equal to 1e-13, a slice far above
  // the sensors): no step the doubles can count; one tick, between the ends (the loop ran
  // forever, k + 1 == k).
  for (const auto& [lo, hi] : {std::pair{-26.4, -26.4 + 4e-14}, std::pair{1e16, 1e16 + 4}, std::pair{-1e300, std::nextafter(-1e300, 0.0)}}) {
    const auto one = niceTicks(lo, hi, 6);
    ASSERT_EQ(one.size(), 1u) << lo;
    EXPECT_GE(one[0], lo);
    EXPECT_LE(one[0], hi);
  }
  EXPECT_EQ(niceTicks(1e6, 1e6 + 10, 5).size(), 6u);  // wide enough: the usual steps
}

TEST(Plot, HeatmapWithColourbarContoursAndLegendIsDrawnAtItsSize) {
  Figure f(640, 480);
  Axes& a = f.axes(0, 0.05, 1, 0.95, true);
  Grid2 g;
  g.nx = 30, g.ny = 20;
  g.x0 = 0, g.x1 = 3, g.y0 = 0, g.y1 = 2;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) g.v.push_back(std::exp(-(g.xc(i) - 1.5) * (g.xc(i) - 1.5) - (g.yc(j) - 1) * (g.yc(j) - 1)));
  a.limits(0, 3, 0, 2);
  a.heatmap(g, Colormap::Viridis, 0, 1, "value");
  a.contour(g, {0.5}, {1, 1, 1}, 1.5, false, "half");
  a.points({1.5}, {1.0}, Marker::Circle, {1, 0, 0}, 8, "peak");
  a.labels("x", "y");
  a.title("test");
  f.title("figure");
  const Image img = f.render();
  EXPECT_EQ(img.width, 640);
  EXPECT_EQ(img.height, 480);
  EXPECT_FALSE(img.uniform());
  EXPECT_GT(img.distinctColours(), 100u);
  // The peak of the map is yellow-green (viridis near 1) beside the marker; a corner cell is dark.
  const double cx = a.px(1.5) + 12, cy = a.py(1.0);
  const Rgba peak = img.at(int(cx), int(cy));
  EXPECT_GT(peak.g, 150);
  const Rgba corner = img.at(int(a.px(0.05)) + 1, int(a.py(0.05)) - 1);
  EXPECT_LT(int(corner.r) + corner.g + corner.b, 300);
  EXPECT_THROW(Figure(10, 10), std::invalid_argument);
}

TEST(Plot, DrawingBeforeLimitsIsALogicError) {
  Figure f(300, 200);
  Axes& a = f.axes(0, 0, 1, 1);
  EXPECT_THROW(a.line({0, 1}, {0, 1}, {0, 0, 0}), std::logic_error);
}

namespace {

// A figure with every kind of mark and text: two panels, a heat map with a colour bar, a
// legend, a rotated axis label and the characters XML escapes.
Figure everyMark() {
  Figure f(640, 480);
  Axes& a = f.axes(0, 0.05, 0.6, 0.95, true);
  Grid2 g;
  g.nx = 8, g.ny = 6;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) g.v.push_back(i + j);
  a.limits(0, 1, 0, 1);
  a.heatmap(g, Colormap::Viridis, 0, 12, "value");
  a.contour(g, {5.5}, {1, 1, 1}, 1.5, true, "level");
  a.points({0.5}, {0.5}, Marker::Triangle, {1, 0, 0}, 8, "a < b & c");
  a.labels("x (cm)", "y (cm)");
  a.title("map");
  Axes& b = f.axes(0.6, 0.05, 0.4, 0.95);
  b.limits(0, 2, 0, 3);
  b.line({0, 1, 2}, {0, 3, 1}, {0, 0, 1}, 1.5, "line");
  b.bars({0, 1, 2}, {1, 2}, {0, 0.5, 0});
  b.arrows({0.5}, {0.5}, {0.5}, {1}, {0, 0, 0});
  b.text(1, 2, "note");
  f.title("figure");
  return f;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(Plot, TheExtensionPicksTheFormat) {
  EXPECT_EQ(plotFormatOf("a/b.png"), PlotFormat::Png);
  EXPECT_EQ(plotFormatOf("B.SVG"), PlotFormat::Svg);
  EXPECT_EQ(plotFormatOf("x.pdf"), PlotFormat::Pdf);
  for (const char* p : {"x.jpg", "x", "dir.svg/x", "x.png.gz", ".", "x.ps"}) EXPECT_EQ(plotFormatOf(p), std::nullopt) << p;
}

TEST(Plot, PngSvgAndPdfShowOneRecord) {
  const Figure f = everyMark();
  // PNG: the raster's bytes; playing the record twice gives the same pixels and bytes.
  EXPECT_TRUE(f.encode(PlotFormat::Png) == pngBytes(f.render()));
  EXPECT_EQ(f.render().rgba, f.render().rgba);
  // SVG: a document of the figure's size in px, each string once as a <text> element (escaped),
  // no glyph outlines; the y label rotated about its anchor.
  const std::string svg = f.encode(PlotFormat::Svg);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("width=\"640px\" height=\"480px\""), std::string::npos) << svg.substr(0, 300);
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
  EXPECT_EQ(svg.find("glyph"), std::string::npos);
  for (const char* s : {">figure</text>", ">map</text>", ">x (cm)</text>", ">value</text>", ">note</text>", ">a &lt; b &amp; c</text>",
                        ">level</text>", ">line</text>"})
    EXPECT_EQ(count(svg, s), 1u) << s;
  const auto y = svg.find(">y (cm)</text>");
  ASSERT_NE(y, std::string::npos);
  EXPECT_NE(svg.substr(svg.rfind("<text", y), y - svg.rfind("<text", y)).find("rotate(-90.000"), std::string::npos);
  EXPECT_EQ(count(svg, "<text "), count(svg, "</text>"));
  EXPECT_EQ(count(svg, "font-weight=\"bold\""), 2u);  // the figure's and the panel's titles
  // PDF: one page, fonts embedded (a FontFile2 stream per face), a fixed date: same bytes twice.
  const std::string pdf = f.encode(PlotFormat::Pdf);
  EXPECT_EQ(pdf.rfind("%PDF-", 0), 0u);
  EXPECT_NE(pdf.find("%%EOF", pdf.size() - 8), std::string::npos);
  EXPECT_NE(pdf.find("/FontFile2"), std::string::npos);
  EXPECT_EQ(count(pdf, "/Type /Page\n") + count(pdf, "/Type /Page "), 1u);
  EXPECT_TRUE(pdf == f.encode(PlotFormat::Pdf));
  EXPECT_TRUE(svg == f.encode(PlotFormat::Svg));
}

TEST(Plot, AMovedFigureKeepsItsPanels) {
  Figure f = everyMark();
  const Image before = f.render();
  Figure g = std::move(f);
  EXPECT_EQ(g.render().rgba, before.rgba);
  EXPECT_EQ(g.width(), 640);
  EXPECT_EQ(g.height(), 480);
}
