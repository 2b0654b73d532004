// OSMesa snapshots (render/snapshot.h) of 000's worked example (scenes/mouse4.toml), rendered
// headless with llvmpipe: the object and the glyphs are where their projections say, the
// picture matches a golden image within a tolerance, and two renders are identical.
// GLINT_UPDATE_GOLDEN=1 rewrites the golden image (then look at it before committing).
#include <fstream>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "glint/render/snapshot.h"
#include "glint/render/style.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_parser.h"

using namespace glint;
using namespace glint::render;

namespace {

const std::string kGolden = std::string(GLINT_SOURCE_DIR) + "/tests/data/golden/mouse4-320x240.png";

struct Fixture {
  scenes::SceneDesc d = scenes::parseSceneFile(std::string(GLINT_SOURCE_DIR) + "/scenes/mouse4.toml");
  scenes::ObjectGeometry g = scenes::buildObject(d);
  Vec3 pos = d.positions.at(0);
};

Projection projectionFor(const Fixture& f, const SnapshotOptions& o) {
  const Camera cam = o.camera ? *o.camera : defaultCamera(f.d, f.g, f.pos, double(o.width) / o.height);
  return projectionOf(cam, sceneExtent(f.d, f.g, f.pos), o.width, o.height);
}

// Mean of a (2 r + 1)^2 block around a projected point.
std::array<double, 3> sampleAt(const Image& img, const Vec2& p, int r = 1) {
  std::array<double, 3> s{0, 0, 0};
  const int x = int(std::floor(p.x())), y = int(std::floor(p.y()));
  const double n = double((2 * r + 1) * (2 * r + 1));
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      const Rgba c = img.at(std::clamp(x + dx, 0, img.width - 1), std::clamp(y + dy, 0, img.height - 1));
      s[0] += c.r / n, s[1] += c.g / n, s[2] += c.b / n;
    }
  return s;
}

}  // namespace

TEST(Snapshot, ObjectAndGlyphsAreWhereTheirProjectionsSay) {
  Fixture f;
  SnapshotOptions o;
  o.width = 640, o.height = 480, o.labels = false, o.lobes = false;
  const Image img = renderSnapshot(f.d, f.g, f.pos, o);
  ASSERT_EQ(img.width, 640);
  ASSERT_EQ(img.height, 480);
  const Projection P = projectionFor(f, o);
  // The ball (gold): at its centre's projection.
  const auto c = sampleAt(img, *P.pixel(f.pos));
  EXPECT_GT(c[0], 150) << "object centre r";
  EXPECT_GT(c[0] - c[2], 60) << "object centre r - b";
  EXPECT_GT(c[1] - c[2], 30) << "object centre g - b";
  // Background (white) well above the scene's projection: the top-left corner.
  const auto bg = sampleAt(img, Vec2(2, 2));
  EXPECT_GT(bg[0] + bg[1] + bg[2], 750);
  const double gs = glyphSize(f.d);
  for (const auto& s : f.d.sensors) {
    const auto e = sampleAt(img, *P.pixel(s.emitterPosition()));
    EXPECT_GT(e[0], 1.8 * e[2]) << s.name << " emitter disc is red";
    EXPECT_GT(e[0], 1.8 * e[1]) << s.name << " emitter disc is red";
    // The receiver's square shows as a blue frame around the disc: 0.62 glyph sizes out (one
    // pixel: seen obliquely, the frame is two or three pixels wide).
    const auto [u, v] = glyphFrame(s.normal);
    for (const Vec3& dir : {u, Vec3(-u), v, Vec3(-v)}) {
      const auto r = sampleAt(img, *P.pixel(s.receiverPosition() + 0.62 * gs * dir), 0);
      EXPECT_GT(r[2], r[0] + 60) << s.name << " receiver square is blue";
      EXPECT_GT(r[2], r[1] + 40) << s.name << " receiver square is blue";
    }
  }
  // With the lobes, the outline's meridian of azimuth 0 where it crosses the parallel at half
  // the cutoff, r = L I(theta) / I0 along that direction, turns red.
  o.lobes = true;
  const Image withLobes = renderSnapshot(f.d, f.g, f.pos, o);
  for (const auto& s : f.d.sensors) {
    const double th = 0.5 * s.emitter.cutoff_rad();
    const Vec3 local(std::sin(th), 0, std::cos(th));
    const Vec3 x = s.emitterPosition() + lobeLength(f.d) * s.emitter.intensityLocal(local) / s.emitter.intensity_W_sr() *
                                             optics::Frame(s.normal).toWorld(local);
    const Vec2 p = *P.pixel(x);
    const auto a = sampleAt(img, p), b = sampleAt(withLobes, p);
    EXPECT_GT(b[0] - b[2], a[0] - a[2] + 10) << s.name << " the lobe's outline is drawn";
  }
}

TEST(Snapshot, LobesAreOutlinesThatLeaveTheGlyphsVisible) {
  // The lobes are drawn as outlines kept clear of the emitters: every pixel of every sensor's
  // glyph (the emitter's disc and the receiver's frame) is the same with and without them,
  // while the outlines change many pixels elsewhere.
  Fixture f;
  SnapshotOptions o;
  o.width = 640, o.height = 480, o.labels = false, o.axes = false;
  o.lobes = false;
  const Image without = renderSnapshot(f.d, f.g, f.pos, o);
  o.lobes = true;
  const Image with = renderSnapshot(f.d, f.g, f.pos, o);
  const Projection P = projectionFor(f, o);
  const double gs = glyphSize(f.d);
  int checked = 0;
  for (const auto& s : f.d.sensors) {
    const auto [u, v] = glyphFrame(s.normal);
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j) {
        const Vec3 x = s.position_m + 0.55 * gs * (i / 4.0 * u + j / 4.0 * v);  // inside the 0.75 half-side, off its edge pixels
        const auto px = P.pixel(x);
        ASSERT_TRUE(px);
        const auto a = sampleAt(without, *px, 0), b = sampleAt(with, *px, 0);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[std::size_t(c)], b[std::size_t(c)], 2.0) << s.name << " glyph point " << i << "," << j;
        ++checked;
      }
  }
  EXPECT_EQ(checked, 4 * 81);
  std::size_t changed = 0;
  for (std::size_t k = 0; k < with.rgba.size(); k += 4)
    changed += std::abs(int(with.rgba[k]) - int(without.rgba[k])) + std::abs(int(with.rgba[k + 2]) - int(without.rgba[k + 2])) > 30;
  EXPECT_GT(changed, 3000u);  // the outlines are there
}

TEST(Snapshot, GlintPointsAreCyanMarkers) {
  // A glint point (Overlays::glints) is a kGlintColour marker at its projection, in front of
  // the ball it lies on.
  Fixture f;
  SnapshotOptions o;
  o.width = 1200, o.height = 900, o.labels = false, o.lobes = false;
  const Vec3 toEye = (defaultCamera(f.d, f.g, f.pos, 1200.0 / 900).eye - f.pos).normalized();
  const Vec3 x = f.pos + f.g.radius_m() * toEye;  // the ball's point nearest the camera
  Overlays ov;
  ov.glints.push_back({"F1 -> F2", x});
  const Image img = renderSnapshot(f.d, f.g, f.pos, o, ov), plain = renderSnapshot(f.d, f.g, f.pos, o);
  const auto px = *projectionFor(f, o).pixel(x);
  const auto m = sampleAt(img, px, 0), b = sampleAt(plain, px, 0);
  EXPECT_GT(m[2], m[0] + 60) << "cyan: blue well above red";
  EXPECT_GT(m[1], m[0] + 60) << "cyan: green well above red";
  EXPECT_GT(b[0], b[2] + 40) << "without it, the gold ball";
}

TEST(Snapshot, AMethodHasItsColourWhateverTheOtherMethodsShown) {
  // One style table (render/style.h): selig's marker has selig's colour when it is the only
  // estimate and when it comes after another, and the two pictures agree at its pixel.
  Fixture f;
  SnapshotOptions o;
  o.width = 480, o.height = 360, o.labels = false, o.lobes = false;
  const Vec3 a = f.pos + Vec3(0.0, -0.015, 0.0), b = f.pos + Vec3(0.0, 0.015, 0.0);
  Overlays alone, after;
  alone.estimates.push_back({"selig", a});
  after.estimates.push_back({"ml", b});
  after.estimates.push_back({"selig", a});
  const Image one = renderSnapshot(f.d, f.g, f.pos, o, alone), two = renderSnapshot(f.d, f.g, f.pos, o, after);
  const Vec2 px = *projectionFor(f, o).pixel(a);
  const auto m1 = sampleAt(one, px), m2 = sampleAt(two, px);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(m1[std::size_t(c)], m2[std::size_t(c)], 1.0) << c;
  const Colour selig = methodStyle("selig").colour, ml = methodStyle("ml").colour;
  EXPECT_GT(m1[0], m1[2] + 20);  // selig is brown (red above blue); ml is blue
  EXPECT_GT(selig[0], selig[2] + 0.3);
  EXPECT_GT(ml[2], ml[0] + 0.5);
  // Names not in the table keep one style each.
  EXPECT_EQ(methodStyle("mine").colour, methodStyle("mine").colour);
  EXPECT_NE(methodStyle("spheroid").colour, methodStyle("sphere").colour);
}

TEST(Snapshot, WorldAxesRunFromThePlanesCorner) {
  // The axes (SnapshotOptions::axes) are dark lines from the sensor-plane rectangle's origin
  // corner along x, y, z; a point a third of the way along each is dark with them, the board's
  // grey (or white) without.
  Fixture f;
  SnapshotOptions o;
  o.width = 480, o.height = 360, o.labels = false, o.lobes = false;
  const Image with = renderSnapshot(f.d, f.g, f.pos, o);
  o.axes = false;
  const Image without = renderSnapshot(f.d, f.g, f.pos, o);
  const scenes::PlaneRect rect = scenes::sensorPlaneRect(f.d);
  const double len = 0.3 * 0.25 * std::max(rect.width, rect.height);  // inside the axis (>= 2/3 of a quarter)
  const Projection P = projectionFor(f, o);
  for (int a = 0; a < 3; ++a) {
    const Vec2 px = *P.pixel(rect.origin + len * Vec3::Unit(a));
    const auto c = sampleAt(with, px, 0), d = sampleAt(without, px, 0);
    EXPECT_LT(c[0] + c[1] + c[2], d[0] + d[1] + d[2] - 150) << "axis " << a;
  }
}

TEST(Snapshot, TheSameInputGivesTheSamePixels) {
  Fixture f;
  SnapshotOptions o;
  o.width = 200, o.height = 150;
  Overlays ov;
  ov.truth = f.pos;
  ov.estimates.push_back({"x", f.pos + Vec3(0.005, 0, 0)});
  ov.rays.push_back({{f.d.sensors[0].emitterPosition(), f.pos, f.d.sensors[1].receiverPosition()}, 1e-3});
  const Image a = renderSnapshot(f.d, f.g, f.pos, o, ov), b = renderSnapshot(f.d, f.g, f.pos, o, ov);
  EXPECT_EQ(a.rgba, b.rgba);
}

TEST(Snapshot, OverlaysAreDrawnWhereTheyBelong) {
  Fixture f;
  SnapshotOptions o;
  o.width = 480, o.height = 360, o.labels = false, o.lobes = false;
  const Image plain = renderSnapshot(f.d, f.g, f.pos, o);
  // An estimate marker 1.5 cm beside the ball, joined to the truth: its colour at its projection.
  Overlays ov;
  ov.truth = f.pos;
  const Vec3 est = f.pos + Vec3(0.0, -0.015, 0.0);
  ov.estimates.push_back({"spheroid", est});
  // The spheroid of pair (F1, F2) through the ball's centre.
  const Vec3 e = f.d.sensors[0].emitterPosition(), r = f.d.sensors[1].receiverPosition();
  ov.spheroid = Overlays::Spheroid{e, r, (f.pos - e).norm() + (f.pos - r).norm()};
  const Image shown = renderSnapshot(f.d, f.g, f.pos, o, ov);
  const Projection P = projectionFor(f, o);
  const auto m = sampleAt(shown, *P.pixel(est));
  const Colour want = methodStyle("spheroid").colour;
  EXPECT_NEAR(m[1] / 255, want[1] * 0.95, 0.25);  // lit marker: near its colour
  EXPECT_GT(m[1], m[0] + 40);                       // spheroid is bluish green
  // The spheroid tints the midpoint between its foci blue-ish (its interior is seen through).
  const Vec2 mid = *P.pixel(0.5 * (e + r));
  const auto a = sampleAt(plain, mid), b = sampleAt(shown, mid);
  EXPECT_GT(b[2] - b[0], a[2] - a[0] + 10);
}

TEST(Snapshot, MatchesTheGoldenImage) {
  Fixture f;
  SnapshotOptions o;
  o.width = 320, o.height = 240;
  const Image img = renderSnapshot(f.d, f.g, f.pos, o);
  if (std::getenv("GLINT_UPDATE_GOLDEN")) {
    std::ofstream(kGolden, std::ios::binary) << pngBytes(img);
    GTEST_SKIP() << "golden image rewritten: " << kGolden;
  }
  ASSERT_TRUE(std::filesystem::exists(kGolden)) << kGolden;
  const Image golden = readPng(kGolden);
  ASSERT_EQ(golden.width, img.width);
  ASSERT_EQ(golden.height, img.height);
  // Tolerance for another Mesa/cairo build: mean absolute difference below 1.5 levels per
  // channel, and at most 1 % of the pixels off by more than 32 levels in any channel.
  double sum = 0;
  std::size_t off = 0;
  for (std::size_t i = 0; i < img.rgba.size(); i += 4) {
    int worst = 0;
    for (int k = 0; k < 3; ++k) {
      const int d = std::abs(int(img.rgba[i + std::size_t(k)]) - int(golden.rgba[i + std::size_t(k)]));
      sum += d;
      worst = std::max(worst, d);
    }
    off += worst > 32;
  }
  const double pixels = double(img.rgba.size() / 4);
  std::printf("golden: mean |diff| %.4f levels per channel, %.4f %% of pixels off by > 32\n", sum / (3 * pixels), 100.0 * double(off) / pixels);
  EXPECT_LT(sum / (3 * pixels), 1.5);
  EXPECT_LT(double(off) / pixels, 0.01);
}

TEST(Snapshot, GlInfoNamesACoreProfileOfLlvmpipe) {
  const std::string info = glInfo();
  std::printf("%s\n", info.c_str());
  EXPECT_NE(info.find("Core Profile"), std::string::npos);
}
