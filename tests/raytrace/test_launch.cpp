// The path launches (raytrace/src/launch.h) against their densities: a chi-square test of each
// sampler's directions against its pdf, integrated over bins in (cos alpha, phi) about the
// tracked object's cone axis with the cone's edge as a bin edge, and each sample's weight
// against the emitter's intensity over that pdf.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include "embree.h"
#include "glint/optics/rng.h"
#include "glint/optics/sobol.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_parser.h"
#include "launch.h"
#include "placed.h"
#include "test_util.h"

namespace glint::raytrace {
namespace {

using optics::Rng;
using optics::SampleStream;

// Bins over the sphere of directions in the frame of `axis`: cos alpha between consecutive
// `mu` edges (descending from 1 to -1), phi in nPhi equal parts. Expected counts integrate the
// density over d(cos alpha) d(phi) with sub x sub midpoint cells per bin.
struct MuPhiBins {
  Frame axis;
  std::vector<double> mu;
  int nPhi;
  std::size_t count() const { return (mu.size() - 1) * std::size_t(nPhi); }
  int binOf(const Vec3& w) const {
    const Vec3 l = axis.toLocal(w);
    std::size_t i = 0;
    while (i + 2 < mu.size() && l.z() < mu[i + 1]) ++i;
    double phi = std::atan2(l.y(), l.x());
    if (phi < 0) phi += 2 * kPi;
    const int k = std::min(nPhi - 1, int(phi / (2 * kPi) * nPhi));
    return int(i) * nPhi + k;
  }
  std::vector<double> expected(const std::function<double(const Vec3&)>& pdf, double n, int sub) const {
    std::vector<double> e(count(), 0.0);
    const double dp = 2 * kPi / nPhi;
    for (std::size_t i = 0; i + 1 < mu.size(); ++i) {
      const double dm = (mu[i] - mu[i + 1]) / sub;
      for (int k = 0; k < nPhi; ++k) {
        double s = 0;
        for (int a = 0; a < sub; ++a)
          for (int b = 0; b < sub; ++b) {
            const double z = mu[i] - (a + 0.5) * dm, phi = (k + (b + 0.5) / sub) * dp;
            const double r = std::sqrt(std::max(0.0, 1 - z * z));
            s += pdf(axis.toWorld(Vec3(r * std::cos(phi), r * std::sin(phi), z)));
          }
        e[i * std::size_t(nPhi) + std::size_t(k)] = n * s * dm * (dp / sub);
      }
    }
    return e;
  }
};

// Edges in cos alpha: `inside` equal parts of [cosMax, 1], `outside` of [-1, cosMax].
std::vector<double> muEdges(double cosMax, int inside, int outside) {
  std::vector<double> mu;
  for (int i = 0; i < inside; ++i) mu.push_back(1 - (1 - cosMax) * i / inside);
  for (int i = 0; i <= outside; ++i) mu.push_back(cosMax - (cosMax + 1) * i / outside);
  return mu;
}

// Draws n directions with `draw` (returning the direction and its weight), checks each weight
// against I(w) / pdf(w) (`flux`: a weight that is the total flux, for the emitter's own
// distribution alone) and the histogram against the pdf.
void checkSampler(const std::string& what, const MuPhiBins& bins, const std::function<std::pair<Vec3, double>(SampleStream&)>& draw,
                  const std::function<double(const Vec3&)>& pdf, const std::function<double(const Vec3&)>& intensity,
                  std::uint64_t stream) {
  const int n = 200000;
  Rng rng(test::testSeed(), 41, stream);
  SampleStream s(rng, SampleStream::Kind::Independent);
  std::vector<double> obs(bins.count(), 0.0);
  for (int i = 0; i < n; ++i) {
    const auto [w, beta] = draw(s);
    ASSERT_NEAR(w.norm(), 1.0, 1e-12) << what;
    const double p = pdf(w);
    ASSERT_GT(p, 0.0) << what << ": a direction drawn where the density is 0";
    if (intensity) {
      ASSERT_TRUE(test::relNear(beta, intensity(w) / p, 1e-9)) << what;
    }
    obs[std::size_t(bins.binOf(w))] += 1;
  }
  const auto res = test::chi2Test(obs, bins.expected(pdf, n, 24), n);
  std::cout << what << ": " << res.summary() << "\n";
  EXPECT_GT(res.pValue, 0.01 / 8) << what << ": " << res.summary();
  EXPECT_NEAR(res.expectedTotal, 1.0, 2e-3) << what << ": the density's integral over the sphere";
}

// The benchmark's Lambert sphere (radius 2 cm, centre 4 cm up over mouse4's layout) with a
// cos^3 emitter, so that the weights I(w) / pdf(w) are not constant over the cone.
scenes::SceneDesc launchScene() {
  return scenes::parseSceneFile(std::string(GLINT_SOURCE_DIR) + "/bench/scenes/sphere-lambert.toml", {"emitter.exponent=3.0"});
}

struct LaunchScene {
  scenes::SceneDesc d = launchScene();
  Device dev;
  Placed pl = place(dev, scenes::buildObject(d, 0), Vec3(0.05, 0.04, 0.04));
  const scenes::SensorDesc& em = d.sensors[0];
  Frame emFrame{em.normal};
  Vec3 e = em.emitterPosition();
};

void withBoard(Placed& pl) { pl.hasBoard = true; }
void withWindow(Placed& pl) {
  pl.hasCover = true;
  pl.coverN = Vec3::UnitZ(), pl.coverT = 0.003, pl.coverIndex = 1.5;
}

TEST(Launch, AroundTheObjectMatchesItsDensity) {
  const struct {
    const char* name;
    std::function<void(Placed&)> setUp;
  } cases[] = {{"the cone alone", [](Placed&) {}}, {"cone + emitter, board", withBoard}, {"cone + emitter, window", withWindow}};
  std::uint64_t stream = 0;
  for (const auto& c : cases) {
    LaunchScene s;
    c.setUp(s.pl);
    const LaunchCone cone = launchCone(s.pl, s.e);
    ASSERT_TRUE(cone.outside);
    if (s.pl.hasCover) {
      EXPECT_LT(cone.cosMax, launchCone(LaunchScene{}.pl, s.e).cosMax) << "the window widens the cone";
    }
    const MuPhiBins bins{cone.frame, muEdges(cone.cosMax, 8, 16), 16};
    checkSampler(
        std::string("launchAround, ") + c.name, bins,
        [&](SampleStream& r) {
          const double u1 = r.uniform(), u2 = r.uniform();
          return launchAround(s.pl, s.em, s.emFrame, cone, u1, u2, r);
        },
        [&](const Vec3& w) { return launchAroundPdf(s.pl, s.em, cone, w); }, [&](const Vec3& w) { return s.em.emitterIntensity(w); },
        stream++);
  }
  // From inside the bounding sphere: the emitter's own distribution, weighted by its flux.
  LaunchScene s;
  s.pl.radius = 1.0;
  const LaunchCone inside = launchCone(s.pl, s.e);
  ASSERT_FALSE(inside.outside);
  checkSampler(
      "launchAround, inside the bounding sphere", MuPhiBins{s.emFrame, muEdges(0.0, 12, 12), 16},
      [&](SampleStream& r) {
        const double u1 = r.uniform(), u2 = r.uniform();
        return launchAround(s.pl, s.em, s.emFrame, inside, u1, u2, r);
      },
      [&](const Vec3& w) { return launchAroundPdf(s.pl, s.em, inside, w); }, [&](const Vec3& w) { return s.em.emitterIntensity(w); },
      stream++);
}

TEST(Launch, TowardsFixedObjectsMatchesItsDensity) {
  // The tracked object, a fixed object beside it, one around the emitter (its own
  // distribution), and a board: four components.
  LaunchScene s;
  s.pl.fixedOf = {-1, 0, 1};
  s.pl.bounds = {{s.pl.centre, s.pl.radius}, {Vec3(0.09, 0.02, 0.03), 0.01}, {s.e, 0.005}};
  withBoard(s.pl);
  std::vector<TowardsCone> buffer;
  const LaunchCone cone = launchCone(s.pl, s.e);
  checkSampler(
      "launchTowards", MuPhiBins{cone.frame, muEdges(cone.cosMax, 8, 16), 16},
      [&](SampleStream& r) {
        const double u1 = r.uniform(), u2 = r.uniform(), u3 = r.uniform();
        return launchTowards(s.pl, s.em, s.emFrame, s.e, u1, u2, u3, buffer);
      },
      [&](const Vec3& w) { return launchTowardsPdf(s.pl, s.em, s.e, w); }, [&](const Vec3& w) { return s.em.emitterIntensity(w); }, 10);
}

TEST(Launch, ReceiverDirectionMatchesItsDensity) {
  for (const bool board : {false, true}) {
    LaunchScene s;
    if (board) withBoard(s.pl);
    const Vec3 y = s.d.sensors[1].receiverPosition();
    const Frame f(s.d.sensors[1].normal);
    const LaunchCone cone = launchCone(s.pl, y);
    const optics::EmitterModel& own = s.em.emitter;  // a cos^3 lobe as the part's own distribution
    auto ownPdf = [&](const Vec3& w) { return own.pdfDirection(f.toLocal(w).z()); };
    checkSampler(
        std::string("launchDirection, ") + (board ? "cone + own, board" : "the cone alone"),
        MuPhiBins{cone.frame, muEdges(cone.cosMax, 8, 16), 16},
        [&](SampleStream& r) {
          const double u1 = r.uniform(), u2 = r.uniform();
          const Vec3 w = launchDirection(s.pl, y, f, u1, u2, r, [&](double a, double b) { return own.sampleDirection(a, b).direction; });
          return std::pair<Vec3, double>(w, 0.0);
        },
        [&](const Vec3& w) { return launchPdf(s.pl, y, w, ownPdf(w)); }, nullptr, 20 + (board ? 1 : 0));
  }
}

}  // namespace
}  // namespace glint::raytrace
