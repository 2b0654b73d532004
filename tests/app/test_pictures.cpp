// Pictures through the command line: `glint render` (size, determinism, overlays), every plot
// (produced, not blank, expected size) and `glint report` (every image it names exists; the
// gap study is reused). The headless-Chromium check of the report is report_chromium.sh.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "cli_run.h"
#include "glint/render/image.h"

namespace fs = std::filesystem;
using clitest::Result;
using clitest::scratch;
using clitest::slurp;
using clitest::src;

namespace {

// Produced, at its size, not blank: more than `minColours` distinct colours.
void expectPicture(const fs::path& p, int w, int h, std::size_t minColours = 20) {
  ASSERT_TRUE(fs::exists(p)) << p;
  const glint::render::Image img = glint::render::readPng(p.string());
  EXPECT_EQ(img.width, w) << p;
  EXPECT_EQ(img.height, h) << p;
  EXPECT_FALSE(img.uniform()) << p;
  EXPECT_GT(img.distinctColours(), minColours) << p;
}

}  // namespace

TEST(CliRender, DefaultSnapshotIs1600x1200AndTwoRunsGiveTheSameBytes) {
  const fs::path a = scratch() / "s1.png", b = scratch() / "s2.png";
  const Result r1 = clitest::glint({"render", src("scenes/mouse4.toml"), "--out", a.string()});
  ASSERT_EQ(r1.code, 0) << r1.err;
  const Result r2 = clitest::glint({"render", src("scenes/mouse4.toml"), "--out", b.string()});
  ASSERT_EQ(r2.code, 0) << r2.err;
  expectPicture(a, 1600, 1200, 200);
  EXPECT_EQ(slurp(a), slurp(b));
}

TEST(CliRender, OverlaysCameraAndBackground) {
  const fs::path a = scratch() / "ov.png", b = scratch() / "ov2.png", c = scratch() / "plain.png";
  const Result r = clitest::glint({"render", src("scenes/mouse4.toml"), "--out", a.string(), "--width", "400", "--height", "300",
                          "--show", "all", "--pair", "F2,F3", "--rays", "8", "--background", "#202030", "--camera",
                          "eye=20,-15,25", "target=6,6,1", "fov=40"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("6 estimates"), std::string::npos) << r.out;  // every method is ok on ideal readings
  EXPECT_NE(r.out.find("4 curves"), std::string::npos) << r.out;      // one per triangle of four sensors
  // The curves meet at the true point for ideal readings (polyline of 240 pieces: within 0.1 mm).
  const auto at = r.out.find("pass within ");
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_LT(std::stod(r.out.substr(at + 12)), 1e-4) << r.out;
  expectPicture(a, 400, 300);
  const glint::render::Image img = glint::render::readPng(a.string());
  EXPECT_EQ(img.at(0, img.height - 1), (glint::render::Rgba{0x20, 0x20, 0x30, 255}));  // the background
  // Same command, same bytes (rays are a pure function of the seed); without overlays it differs.
  ASSERT_EQ(clitest::glint({"render", src("scenes/mouse4.toml"), "--out", b.string(), "--width", "400", "--height", "300", "--show",
                   "all", "--pair", "F2,F3", "--rays", "8", "--background", "#202030", "--camera", "eye=20,-15,25",
                   "target=6,6,1", "fov=40"})
                .code,
            0);
  EXPECT_EQ(slurp(a), slurp(b));
  ASSERT_EQ(clitest::glint({"render", src("scenes/mouse4.toml"), "--out", c.string(), "--width", "400", "--height", "300",
                   "--background", "#202030", "--camera", "eye=20,-15,25", "target=6,6,1", "fov=40"})
                .code,
            0);
  EXPECT_NE(slurp(a), slurp(c));
}

TEST(CliRender, RayTracedSceneWithRays) {
  // The Lambert ball is ray-traced for the estimates; the paths come from raytrace/paths.h.
  const fs::path a = scratch() / "lam.png";
  const Result r = clitest::glint({"render", src("scenes/mouse4-lambert.toml"), "--out", a.string(), "--width", "320", "--height",
                          "240", "--show", "rays,estimates", "--rays", "16", "--set", "simulation.samples=2000", "--set",
                          "simulation.model=\"raytrace\""});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("ray paths"), std::string::npos) << r.out;
  expectPicture(a, 320, 240);
}

TEST(CliRender, RaysOfAMeshThatEnclosesTheEmitters) {
  // The hand's bounding sphere holds the emitters: the paths start from the emitters' own
  // pattern (raytrace/paths.h) and some meet the hand.
  const fs::path a = scratch() / "hand.png";
  const Result r = clitest::glint({"render", src("scenes/hand-left.toml"), "--out", a.string(), "--width", "240", "--height",
                                   "180", "--show", "rays", "--rays", "16"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("ray paths"), std::string::npos) << r.out;
  expectPicture(a, 240, 180);
}

TEST(CliPlot, IntensityIrradianceAndLayoutPlots) {
  const fs::path i = scratch() / "int.png", v = scratch() / "int-x.png", ir = scratch() / "irr.png", l = scratch() / "lay.png";
  Result r = clitest::glint({"plot", "intensity", src("scenes/mouse4.toml"), "--out", i.string(), "--grid", "21", "--size", "800x600"});
  ASSERT_EQ(r.code, 0) << r.err;
  expectPicture(i, 800, 600, 100);
  r = clitest::glint({"plot", "intensity", src("scenes/mouse4.toml"), "--out", v.string(), "--grid", "15", "--slice", "x=5", "--pair",
             "F3,F3"});
  ASSERT_EQ(r.code, 0) << r.err;
  expectPicture(v, 1400, 1050, 100);
  r = clitest::glint({"plot", "irradiance", src("scenes/mouse4-lambert.toml"), "--out", ir.string(), "--res", "16", "--set",
             "simulation.samples=2000", "--set", "simulation.model=\"raytrace\"", "--size", "900x500"});
  ASSERT_EQ(r.code, 0) << r.err;
  expectPicture(ir, 900, 500, 50);
  r = clitest::glint({"plot", "layout", src("scenes/mouse4.toml"), "--out", l.string(), "--point", "4,3.5,2", "--size", "700x600"});
  ASSERT_EQ(r.code, 0) << r.err;
  expectPicture(l, 700, 600);
  const fs::path c = scratch() / "crlb.png";
  r = clitest::glint({"plot", "crlb", src("scenes/tri-1pd.toml"), "--out", c.string(), "--grid", "15", "--gain", "known", "--slice", "y=2"});
  ASSERT_EQ(r.code, 0) << r.err;
  expectPicture(c, 1800, 820, 50);
}

TEST(CliPlot, GapMapsHistogramsAndBiasArrows) {
  const fs::path g = scratch() / "gapplots";
  ASSERT_EQ(clitest::glint({"gap", src("scenes/mouse4.toml"), "--out", g.string(), "--quiet"}).code, 0);
  const Result r = clitest::glint({"plot", "gap", g.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"gap-map.png", "gap-hist.png", "gap-bias.png"}) expectPicture(g / f, 1500, 900);
  // The gap per pair: 16 panels in 4 columns.
  const Result p = clitest::glint({"plot", "pairs", g.string(), "--units", "mm"});
  ASSERT_EQ(p.code, 0) << p.err;
  for (const char* f : {"pairs-ratio.png", "pairs-exponent.png"}) expectPicture(g / f, 2080, 1940, 100);
  const Result bad = clitest::glint({"plot", "pairs", g.string(), "--model", "cubic"});
  EXPECT_EQ(bad.code, 2) << bad.err;
}

TEST(CliPlot, PaperFigures8_10_11) {
  const fs::path f8 = scratch() / "fig8.png", f10 = scratch() / "fig10.png", f11 = scratch() / "fig11.png";
  Result r = clitest::glint({"paper", "fig8", "--plot", f8.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("outside the first-order bounds"), std::string::npos);
  expectPicture(f8, 1600, 760, 50);
  r = clitest::glint({"paper", "fig10", "--plot", f10.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  expectPicture(f10, 1800, 700);
  r = clitest::glint({"paper", "fig11", "--plot", f11.string(), "--ny", "9", "--nz", "7", "--samples", "500"});
  ASSERT_EQ(r.code, 0) << r.err;
  expectPicture(f11, 1600, 720);
}

TEST(CliReport, WritesEveryImageItNamesAndReusesTheGapStudy) {
  const fs::path d = scratch() / "report";
  Result r = clitest::glint({"report", src("scenes/mouse4.toml"), "--out", d.string(), "--width", "400"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string html = slurp(d / "report.html");
  ASSERT_FALSE(html.empty());
  // No external links: no scheme anywhere in a src or href.
  EXPECT_EQ(html.find("http"), std::string::npos);
  std::size_t images = 0;
  for (std::size_t p = html.find("<img src=\""); p != std::string::npos; p = html.find("<img src=\"", p + 1)) {
    const std::size_t a = p + 10, b = html.find('"', a);
    const std::string file = html.substr(a, b - a);
    EXPECT_TRUE(fs::exists(d / file)) << file;
    ++images;
  }
  EXPECT_GE(images, 7u);
  EXPECT_NE(html.find("<table>"), std::string::npos);  // the gap table
  // Where the light reflects: the object from below with the glint points (a mirror ball), and
  // the cumulative error of both models.
  EXPECT_NE(html.find("<h2 id=\"object\">"), std::string::npos);
  EXPECT_NE(html.find("<img src=\"snapshot-object.png\""), std::string::npos);
  EXPECT_NE(html.find("<img src=\"gap-cdf.png\""), std::string::npos);
  {
    const glint::render::Image obj = glint::render::readPng((d / "snapshot-object.png").string());
    std::size_t cyan = 0;
    for (int y = 0; y < obj.height; ++y)
      for (int x = 0; x < obj.width; ++x) {
        const auto p = obj.at(x, y);
        cyan += p.g > p.r + 60 && p.b > p.r + 60;
      }
    EXPECT_GT(cyan, 20u) << "glint markers";
  }
  r = clitest::glint({"report", src("scenes/mouse4.toml"), "--out", d.string(), "--width", "400"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("reusing the gap study"), std::string::npos) << r.out;
  // Another scene (an override) is not reused.
  r = clitest::glint({"report", src("scenes/mouse4.toml"), "--out", d.string(), "--width", "400", "--set", "object.radius=0.4"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.find("reusing"), std::string::npos) << r.out;
}

TEST(CliReport, TheSceneTableShowsOnlyThePartsASensorHas) {
  // tri-1pd: three lone LEDs and a lone photodiode. A lone LED has no receiver columns, the
  // photodiode no emitter columns; a co-located sensor (mouse4) has both, cutoffs included.
  const fs::path d = scratch() / "report_parts";
  Result r = clitest::glint({"report", src("scenes/tri-1pd.toml"), "--out", d.string(), "--width", "400"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::string html = slurp(d / "report.html");
  EXPECT_NE(html.find("<tr><td>L1</td><td>(2, 0, 0)</td><td>1</td><td>1</td><td>90</td><td>-</td><td>-</td><td>-</td><td>-</td></tr>"),
            std::string::npos) << html.substr(0, 3000);
  EXPECT_NE(html.find("<tr><td>PD</td><td>(0, 0, 0)</td><td>-</td><td>-</td><td>-</td><td>1e-06</td><td>1</td><td>90</td><td>1</td></tr>"),
            std::string::npos);
  const fs::path m = scratch() / "report_both";
  r = clitest::glint({"report", src("scenes/mouse4.toml"), "--out", m.string(), "--width", "400"});
  ASSERT_EQ(r.code, 0) << r.err;
  html = slurp(m / "report.html");
  EXPECT_NE(html.find("<tr><td>F1</td><td>(3, 2, 0)</td><td>1</td><td>1</td><td>90</td><td>1e-06</td><td>1</td><td>90</td><td>1</td></tr>"),
            std::string::npos) << html.substr(0, 3000);
}

namespace {

// The fill colours of the histogram bars (cairo writes them as "fill:rgb(R%,G%,B%);fill-opacity:0.75").
std::set<std::string> barColours(const std::string& svg) {
  std::set<std::string> out;
  const std::string tail = ";fill-opacity:0.75;";
  for (auto at = svg.find(tail); at != std::string::npos; at = svg.find(tail, at + 1)) {
    const auto from = svg.rfind("fill:rgb(", at);
    out.insert(svg.substr(from, at - from));
  }
  return out;
}

}  // namespace

TEST(CliPlot, AMethodHasOneColourInEveryPicture) {
  // The histograms of studies of selig alone, spheroid alone and spheroid + selig: each
  // method's bars have its own colour in every one (the style table of render/style.h, not
  // the method's place in the list, which would give both lone methods the first colour).
  const fs::path one = scratch() / "gap-selig", other = scratch() / "gap-spheroid", two = scratch() / "gap-two";
  const std::pair<fs::path, const char*> runs[] = {{one, "selig"}, {other, "spheroid"}, {two, "spheroid,selig"}};
  for (const auto& [d, m] : runs) {
    ASSERT_EQ(clitest::glint({"gap", src("scenes/mouse4.toml"), "--out", d.string(), "--quiet", "--methods", m}).code, 0) << m;
    ASSERT_EQ(clitest::glint({"plot", "gap", d.string(), "--format", "svg"}).code, 0) << d;
  }
  const auto a = barColours(slurp(one / "gap-hist.svg")), c = barColours(slurp(other / "gap-hist.svg"));
  const auto b = barColours(slurp(two / "gap-hist.svg"));
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NE(*a.begin(), *c.begin());
  EXPECT_EQ(b, (std::set<std::string>{*a.begin(), *c.begin()}));
}

TEST(CliRender, ObjectColouredByItsIrradiance) {
  // --object-colour irradiance: the ball's cells lit by F1 are coloured (Inferno), those in
  // its shadow grey, a colour bar at the right edge; a mirror has no map (exit 2).
  const fs::path a = scratch() / "oc.png", plain = scratch() / "oc-plain.png";
  const std::vector<std::string> common = {"render", src("scenes/mouse4-lambert.toml"), "--width", "400", "--height", "300",
                                           "--no-lobes", "--no-labels", "--pair", "F1,F2", "--set", "simulation.samples=20000"};
  std::vector<std::string> args = common;
  args.insert(args.end(), {"--out", a.string(), "--object-colour", "irradiance"});
  Result r = clitest::glint(args);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(", 1 glint points)"), std::string::npos) << r.out;  // the pair's glint point is marked
  args = common;
  args.insert(args.end(), {"--out", plain.string()});
  ASSERT_EQ(clitest::glint(args).code, 0);
  const glint::render::Image img = glint::render::readPng(a.string()), ref = glint::render::readPng(plain.string());
  ASSERT_EQ(img.width, 400);
  std::size_t changed = 0, greyish = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < 300; ++x) {  // left of the colour bar
      const auto p = img.at(x, y), q = ref.at(x, y);
      if (p == q) continue;
      ++changed;
      greyish += std::abs(int(p.r) - int(p.g)) < 12 && std::abs(int(p.g) - int(p.b)) < 12;
    }
  EXPECT_GT(changed, 100u);  // the ball is recoloured
  EXPECT_GT(greyish, 10u);   // its unlit side
  EXPECT_LT(greyish, changed);
  // The bar: Inferno's bright end near the top of the right margin, dark end near the bottom.
  bool bright = false, dark = false;
  for (int x = 330; x < 400; ++x) {
    const auto t = img.at(x, 70), b = img.at(x, 235);
    bright = bright || (t.r > 200 && t.g > 200 && t.b > 80);
    dark = dark || (b.r < 40 && b.g < 40 && b.b < 60);
  }
  EXPECT_TRUE(bright);
  EXPECT_TRUE(dark);
  // detected: where the light reaching F2 last reflected (a part of the lit cap) is coloured too.
  const fs::path det = scratch() / "od.png";
  args = common;
  args.insert(args.end(), {"--out", det.string(), "--object-colour", "detected"});
  r = clitest::glint(args);
  ASSERT_EQ(r.code, 0) << r.err;
  const glint::render::Image dimg = glint::render::readPng(det.string());
  std::size_t dchanged = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < 300; ++x) dchanged += !(dimg.at(x, y) == ref.at(x, y));
  EXPECT_GT(dchanged, 100u);
  const Result bad = clitest::glint({"render", src("scenes/mouse4.toml"), "--out", (scratch() / "m.png").string(), "--object-colour",
                                     "irradiance"});
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("material.model"), std::string::npos) << bad.err;
  EXPECT_EQ(clitest::glint({"render", src("scenes/mouse4-lambert.toml"), "--out", (scratch() / "x.png").string(), "--object-colour", "heat"}).code, 2);
}

TEST(CliRender, ShowGlintsMarksEveryMeasuredPair) {
  // --show glints: one marker per measured pair (mouse4 measures all 16, tri-1pd 3); "all"
  // includes them; an unknown overlay's message lists glints.
  auto run = [&](const std::string& scene, const std::string& show) {
    return clitest::glint({"render", src(scene), "--out", (scratch() / "g.png").string(), "--width", "160", "--height", "120", "--show", show});
  };
  Result r = run("scenes/mouse4.toml", "glints");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(", 16 glint points)"), std::string::npos) << r.out;
  r = run("scenes/tri-1pd.toml", "glints");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(", 3 glint points)"), std::string::npos) << r.out;
  r = run("scenes/mouse4.toml", "all");
  EXPECT_NE(r.out.find("16 glint points"), std::string::npos) << r.out;
  r = run("scenes/mouse4.toml", "glint");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("glints"), std::string::npos) << r.err;
}

TEST(CliRender, FovIsTheCamerasFieldOfView) {
  const fs::path a = scratch() / "fov1.png", b = scratch() / "fov2.png", c = scratch() / "fov3.png";
  const std::vector<std::string> base = {"render", src("scenes/mouse4.toml"), "--width", "160", "--height", "120"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> v = base;
    v.insert(v.end(), extra.begin(), extra.end());
    return clitest::glint(v);
  };
  ASSERT_EQ(with({"--out", a.string(), "--fov", "60"}).code, 0);
  ASSERT_EQ(with({"--out", b.string(), "--camera", "fov=60"}).code, 0);
  ASSERT_EQ(with({"--out", c.string()}).code, 0);
  EXPECT_EQ(slurp(a), slurp(b));
  EXPECT_NE(slurp(a), slurp(c));
  EXPECT_EQ(with({"--out", c.string(), "--fov", "60", "--camera", "fov=30"}).code, 2);
  EXPECT_EQ(with({"--out", c.string(), "--fov", "0.5"}).code, 2);
  // A key given twice is refused, not silently the last one.
  const fs::path d = scratch() / "fov4.png";
  const auto twice = with({"--out", d.string(), "--camera", "eye=5,4,20", "target=5,4,0", "eye=1,1,1"});
  EXPECT_EQ(twice.code, 2);
  EXPECT_NE(twice.err.find("--camera eye=1,1,1: eye is given twice"), std::string::npos) << twice.err;
  EXPECT_FALSE(fs::exists(d));
  // A point beyond the scene's range is named (it was "up is parallel to the view direction");
  // an up of any magnitude a double holds is a direction: 1e308 is the default +z, 1e-320 too.
  const auto far = with({"--out", d.string(), "--camera", "eye=1e308,0,0"});
  EXPECT_EQ(far.code, 2);
  EXPECT_NE(far.err.find("--camera eye=1e308,0,0: out of range (within 1e6 m"), std::string::npos) << far.err;
  ASSERT_EQ(with({"--out", a.string(), "--camera", "up=0,0,1e308"}).code, 0);
  ASSERT_EQ(with({"--out", b.string(), "--camera", "up=0,0,1e-320"}).code, 0);
  EXPECT_EQ(slurp(a), slurp(c));
  EXPECT_EQ(slurp(b), slurp(c));
  // A top view without an up of the user's takes +y as up (the image of up=0,1,0); with up
  // along the view it is refused.
  const fs::path top = scratch() / "top.png", north = scratch() / "north.png";
  ASSERT_EQ(with({"--out", top.string(), "--camera", "eye=5,4,20", "target=5,4,0"}).code, 0);
  ASSERT_EQ(with({"--out", north.string(), "--camera", "eye=5,4,20", "target=5,4,0", "up=0,1,0"}).code, 0);
  EXPECT_EQ(slurp(top), slurp(north));
  const auto along = with({"--out", d.string(), "--camera", "eye=5,4,20", "target=5,4,0", "up=0,0,-2"});
  EXPECT_EQ(along.code, 2);
  EXPECT_NE(along.err.find("--camera: up is parallel to the view direction"), std::string::npos) << along.err;
}

TEST(CliRender, RayColoursHaveAColourBar) {
  // --show rays colours the paths by carried power: the bar (Inferno 0.1..0.9) at the right edge.
  const fs::path a = scratch() / "rays-bar.png", b = scratch() / "no-rays.png";
  ASSERT_EQ(clitest::glint({"render", src("scenes/mouse4.toml"), "--out", a.string(), "--width", "400", "--height", "300", "--show",
                            "rays", "--no-lobes"})
                .code,
            0);
  ASSERT_EQ(clitest::glint({"render", src("scenes/mouse4.toml"), "--out", b.string(), "--width", "400", "--height", "300", "--no-lobes"}).code,
            0);
  const glint::render::Image img = glint::render::readPng(a.string()), ref = glint::render::readPng(b.string());
  bool bright = false, dark = false, plainBar = false;
  for (int x = 330; x < 400; ++x) {
    const auto t = img.at(x, 70), d = img.at(x, 235), r = ref.at(x, 70);
    bright = bright || (t.r > 200 && t.g > 150 && t.b < 120);  // inferno(0.9): yellow-orange
    dark = dark || (d.r < 60 && d.g < 30 && d.b > 40);           // inferno(0.1): dark purple
    plainBar = plainBar || (r.r > 200 && r.g > 150 && r.b < 120);
  }
  EXPECT_TRUE(bright);
  EXPECT_TRUE(dark);
  EXPECT_FALSE(plainBar);
}
