// Datasheet patterns (optics/pattern.h): a table of cos^m is cos^m to rounding, the emitter
// built from it is the cos^m emitter, the sampler of a Gaussian beam passes chi2 against its
// pdf, and bad tables are input errors.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "glint/optics/emitter.h"
#include "glint/optics/error.h"
#include "glint/optics/pattern.h"
#include "glint/optics/receiver.h"
#include "glint/optics/rng.h"
#include "test_util.h"

using namespace glint;
using namespace glint::optics;

namespace {

// A Gaussian beam: I(theta) = exp(-ln 2 (theta / theta_half)^2), tabulated every `stepDeg`.
std::vector<std::pair<double, double>> gaussianBeam(double halfDeg, double stepDeg, double lastDeg) {
  std::vector<std::pair<double, double>> t;
  for (double a = 0; a <= lastDeg + 1e-9; a += stepDeg) t.push_back({a, std::exp(-std::log(2.0) * (a / halfDeg) * (a / halfDeg))});
  return t;
}

std::string errorOf(const std::vector<std::pair<double, double>>& t) {
  try {
    AngularPattern::fromTable(t, "p.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace

TEST(Pattern, ATableOfCosinePowerIsCosinePower) {
  for (double m : {1.0, 2.5, 11.2}) {
    const AngularPattern p = AngularPattern::cosinePower(m, 90, 90.0);
    const double muLin = std::cos(89.0 * kPi / 180);  // the last interval ends at 0: linear in mu
    for (int i = 0; i <= 1000; ++i) {
      const double mu = muLin + (1 - muLin) * i / 1000.0;
      EXPECT_NEAR(p.value(mu), std::pow(mu, m), 1e-12 * std::pow(mu, m) + 1e-300) << "m " << m << " mu " << mu;
    }
    for (double lo : {muLin, 0.3, 0.9, 0.999})
      EXPECT_NEAR(p.integral(lo) - p.integral(1.0), (1 - std::pow(lo, m + 1)) / (m + 1), 1e-12) << m << " " << lo;
  }
  // cos^1 is linear in mu: exact down to 90 degrees too.
  const AngularPattern one = AngularPattern::cosinePower(1.0, 18, 90.0);
  EXPECT_NEAR(one.value(0.01), 0.01, 1e-15);
  EXPECT_NEAR(one.integral(0.0), 0.5, 1e-14);
  EXPECT_EQ(one.value(-0.1), 0.0);
}

TEST(Pattern, EmitterAndReceiverFromACosineTableAreTheCosineOnes) {
  for (double m : {1.0, 4.0})
    for (double cutoffDeg : {90.0, 50.0}) {
      const auto table = std::make_shared<const AngularPattern>(AngularPattern::cosinePower(m, 180, 90.0));
      const EmitterModel a(0.3, m, degToRad(cutoffDeg), 0.0), b(0.3, table, degToRad(cutoffDeg), 0.0);
      const double tol = 1e-9;
      EXPECT_TRUE(test::relNear(b.totalFlux_W(), a.totalFlux_W(), m == 1 || cutoffDeg < 89 ? tol : 1e-6)) << m << " " << cutoffDeg;
      for (double th = 0; th < cutoffDeg && th < 89.5; th += 3.7) {
        const double mu = std::cos(degToRad(th));
        EXPECT_TRUE(test::relNear(b.intensity(mu), a.intensity(mu), tol)) << th;
        EXPECT_TRUE(test::relNear(b.pdfDirection(mu), a.pdfDirection(mu), m == 1 || cutoffDeg < 89 ? tol : 1e-6)) << th;
        EXPECT_TRUE(test::relNear(b.fluxFractionWithin(mu), a.fluxFractionWithin(mu), m == 1 || cutoffDeg < 89 ? tol : 1e-6)) << th;
      }
      const ReceiverModel ra(1e-6, m, degToRad(cutoffDeg), 0.5), rb(1e-6, table, degToRad(cutoffDeg), 0.5);
      for (double th = 0; th < cutoffDeg && th < 89.5; th += 3.7)
        EXPECT_TRUE(test::relNear(rb.response(std::cos(degToRad(th))), ra.response(std::cos(degToRad(th))), tol)) << th;
      EXPECT_EQ(rb.response(std::cos(degToRad(cutoffDeg + 0.1))), 0.0);
    }
}

// The pattern's total flux against quadrature in theta (independent of its closed forms).
TEST(Pattern, FluxOfAGaussianBeamMatchesQuadrature) {
  const auto p = std::make_shared<const AngularPattern>(AngularPattern::fromTable(gaussianBeam(10.0, 2.0, 60.0), "beam"));
  const EmitterModel e(2.0, p, kPi / 2, 0.0);
  const double q = 2 * kPi * test::simpson([&](double t) { return e.intensity(std::cos(t)) * std::sin(t); }, 0.0, degToRad(60.0), 60000);
  EXPECT_TRUE(test::relNear(e.totalFlux_W(), q, 1e-8));
  // Between the nodes the power law is monotone: the beam falls everywhere.
  double last = 2.1;
  for (double t = 0; t < 60; t += 0.05) {
    const double v = e.intensity(std::cos(degToRad(t)));
    EXPECT_LE(v, last * (1 + 1e-12)) << t;
    last = v;
  }
}

TEST(Pattern, SamplerChi2AgainstPdf) {
  const std::uint64_t seed = test::testSeed();
  int idx = 0;
  for (const auto& [table, cutoffDeg] : std::vector<std::pair<std::vector<std::pair<double, double>>, double>>{
           {gaussianBeam(10.0, 2.0, 60.0), 90.0},
           {gaussianBeam(25.0, 5.0, 90.0), 70.0},
           {{{0, 1.0}, {20, 0.9}, {40, 1.2}, {60, 0.3}, {80, 0.0}}, 90.0}}) {  // a side lobe
    const auto p = std::make_shared<const AngularPattern>(AngularPattern::fromTable(table, "t"));
    const EmitterModel e(1.0, p, degToRad(cutoffDeg), 0.0);
    const double alphaMax = std::min(degToRad(cutoffDeg), std::acos(p->muLast()));
    test::DirectionBins bins{30, 24, std::min(alphaMax, kPi / 2), [](const Vec3& w) { return w; }, [](const Vec3& w) { return w; }};
    const int n = 400000;
    std::vector<double> obs(30 * 24, 0.0);
    Rng rng(seed, 0, static_cast<std::uint64_t>(1000 + idx++));
    for (int i = 0; i < n; ++i) {
      const auto s = e.sampleDirection(rng.uniform(), rng.uniform());
      ASSERT_NEAR(s.direction.norm(), 1.0, 1e-12);
      ASSERT_GT(s.pdf, 0.0);
      ASSERT_NEAR(s.pdf, e.pdfDirection(s.direction.z()), 1e-9 * s.pdf);
      const int b = bins.binOf(s.direction);
      if (b >= 0) obs[static_cast<std::size_t>(b)] += 1;
    }
    const auto exp = bins.expected([&](const Vec3& w) { return e.pdfDirection(w.z()); }, n, 8);
    const auto r = test::chi2Test(obs, exp, n);
    std::cout << "pattern of " << table.size() << " rows, cutoff " << cutoffDeg << ": " << r.summary() << "\n";
    EXPECT_GT(r.pValue, 0.01 / 3) << r.summary();
  }
}

TEST(Pattern, BadTablesAreInputErrors) {
  EXPECT_NE(errorOf({{0, 1}}).find("at least two"), std::string::npos);
  EXPECT_NE(errorOf({{5, 1}, {10, 0.5}}).find("first angle must be 0"), std::string::npos);
  EXPECT_NE(errorOf({{0, 1}, {10, 0.5}, {10, 0.4}}).find("increase strictly"), std::string::npos);
  EXPECT_NE(errorOf({{0, 1}, {95, 0.5}}).find("at most 90"), std::string::npos);
  EXPECT_NE(errorOf({{0, 1}, {10, -0.5}}).find(">= 0"), std::string::npos);
  EXPECT_NE(errorOf({{0, 0}, {10, 0.5}}).find("axis must be > 0"), std::string::npos);
  EXPECT_NE(errorOf({{0, 1}, {10, NAN}}).find("finite"), std::string::npos);
  EXPECT_NE(errorOf({{0, 1}, {10, NAN}}).find("p.csv: row 2"), std::string::npos);
  // The pattern lives in cos(angle): rows whose cosines are equal in doubles, and values whose
  // ratio to the axis's overflows, were accepted and failed an internal check later (exit 1).
  EXPECT_EQ(errorOf({{0, 1}, {1e-7, 0}}), "p.csv: row 2 (1e-07 deg, 0): too close to the previous angle (the same cos(angle) in double precision)");
  EXPECT_EQ(errorOf({{0, 1e-300}, {10, 1e300}}), "p.csv: row 2 (10 deg, 1e+300): the value relative to the axis's is beyond the doubles");
  EXPECT_EQ(errorOf({{0, 1}, {1e-5, 0}}), "<no error>");  // cos(1e-5 deg) = 1 - 1.5e-14: resolved
}

// Two planes (pattern.h): v(mu, phi) = v0 cos^2 phi + v90 sin^2 phi.
namespace {

struct TwoPlanes {
  std::shared_ptr<const AngularPattern> p0, p90;
};
TwoPlanes narrowWide() {
  return {std::make_shared<const AngularPattern>(AngularPattern::fromTable(gaussianBeam(12.0, 2.0, 70.0), "plane 0")),
          std::make_shared<const AngularPattern>(AngularPattern::fromTable(gaussianBeam(35.0, 5.0, 90.0), "plane 90"))};
}

}  // namespace

TEST(Pattern, TwoPlanesAreEachPlaneAndTheEllipticalMeanBetween) {
  const TwoPlanes t = narrowWide();
  const EmitterModel e(2.0, t.p0, kPi / 2, 0.0, t.p90);
  const ReceiverModel r(1e-6, t.p0, t.p90, kPi / 2, 1.0);
  for (double deg = 0; deg < 70; deg += 3.7) {
    const double th = degToRad(deg), c = std::cos(th), s = std::sin(th);
    for (const double phi : {0.0, 0.3, 1.1, kPi / 2, 2.0, kPi, 4.0}) {
      const Vec3 d(s * std::cos(phi), s * std::sin(phi), c);
      const double c2 = std::cos(phi) * std::cos(phi);
      const double want = t.p0->value(c) * c2 + t.p90->value(c) * (1 - c2);
      EXPECT_NEAR(e.intensityLocal(d), 2.0 * want, 1e-12 * 2.0);
      EXPECT_NEAR(r.responseLocal(d), want, 1e-12);
      EXPECT_NEAR(e.pdfDirectionLocal(d) * e.totalFlux_W(), e.intensityLocal(d), 1e-12 * (1 + e.intensityLocal(d)));
    }
    EXPECT_NEAR(e.intensity(c), 2.0 * 0.5 * (t.p0->value(c) + t.p90->value(c)), 1e-12);  // the azimuthal mean
  }
  // Both planes equal: the rotationally symmetric pattern, to rounding.
  const EmitterModel sym(2.0, t.p0, kPi / 2, 0.0), both(2.0, t.p0, kPi / 2, 0.0, t.p0);
  EXPECT_NEAR(both.totalFlux_W(), sym.totalFlux_W(), 1e-14 * sym.totalFlux_W());
  EXPECT_NEAR(both.intensityLocal(Vec3(0.3, 0.4, std::sqrt(0.75))), sym.intensity(std::sqrt(0.75)), 1e-14);
}

TEST(Pattern, TwoPlaneFluxMatchesQuadratureOverTheSphere) {
  const TwoPlanes t = narrowWide();
  for (const double cutoffDeg : {90.0, 50.0}) {
    const EmitterModel e(1.5, t.p0, degToRad(cutoffDeg), 0.0, t.p90);
    // Phi = int dphi int sin(theta) dtheta I(theta, phi), by Simpson in both angles.
    const double q = test::simpson(
        [&](double phi) {
          return test::simpson(
              [&](double th) {
                return e.intensityLocal(Vec3(std::sin(th) * std::cos(phi), std::sin(th) * std::sin(phi), std::cos(th))) * std::sin(th);
              },
              0.0, degToRad(cutoffDeg), 4000);
        },
        0.0, 2 * kPi, 400);
    EXPECT_TRUE(test::relNear(e.totalFlux_W(), q, 1e-6)) << e.totalFlux_W() << " vs " << q;
    EXPECT_NEAR(e.fluxFractionWithin(std::cos(degToRad(20.0))) * e.totalFlux_W(),
                test::simpson(
                    [&](double phi) {
                      return test::simpson(
                          [&](double th) {
                            return e.intensityLocal(Vec3(std::sin(th) * std::cos(phi), std::sin(th) * std::sin(phi), std::cos(th))) *
                                   std::sin(th);
                          },
                          0.0, degToRad(20.0), 4000);
                    },
                    0.0, 2 * kPi, 400),
                1e-6 * e.totalFlux_W());
  }
}

TEST(Pattern, TwoPlaneSamplerChi2AgainstPdf) {
  const std::uint64_t seed = test::testSeed();
  const TwoPlanes t = narrowWide();
  int idx = 0;
  for (const double cutoffDeg : {90.0, 45.0}) {
    const EmitterModel e(1.0, t.p0, degToRad(cutoffDeg), 0.0, t.p90);
    test::DirectionBins bins{30, 24, degToRad(cutoffDeg), [](const Vec3& w) { return w; }, [](const Vec3& w) { return w; }};
    const int n = 400000;
    std::vector<double> obs(30 * 24, 0.0);
    Rng rng(seed, 0, static_cast<std::uint64_t>(2000 + idx++));
    for (int i = 0; i < n; ++i) {
      const auto s = e.sampleDirection(rng.uniform(), rng.uniform());
      ASSERT_NEAR(s.direction.norm(), 1.0, 1e-12);
      ASSERT_GT(s.pdf, 0.0);
      ASSERT_NEAR(s.pdf, e.pdfDirectionLocal(s.direction), 1e-9 * s.pdf);
      const int b = bins.binOf(s.direction);
      if (b >= 0) obs[static_cast<std::size_t>(b)] += 1;
    }
    const auto exp = bins.expected([&](const Vec3& w) { return e.pdfDirectionLocal(w); }, n, 8);
    const auto r = test::chi2Test(obs, exp, n);
    std::cout << "two planes, cutoff " << cutoffDeg << ": " << r.summary() << "\n";
    EXPECT_GT(r.pValue, 0.01 / 2) << r.summary();
  }
  // The azimuth sampler alone: density cos^2(phi) / pi, and sin^2 shifted by 90 deg.
  for (const bool sine : {false, true}) {
    const int nb = 36, n = 200000;
    std::vector<double> obs(nb, 0.0), exp(nb, 0.0);
    Rng rng(seed, 1, sine ? 7u : 8u);
    for (int i = 0; i < n; ++i) {
      const double phi = sampleAzimuthCos2(rng.uniform(), sine);
      ASSERT_TRUE(phi >= 0 && phi < 2 * kPi) << phi;
      obs[std::size_t(std::min(nb - 1, int(phi / (2 * kPi) * nb)))] += 1;
    }
    for (int b = 0; b < nb; ++b) {
      // F(phi) = (2 phi + sin 2 phi) / (4 pi), shifted by pi/2 for sin^2.
      auto F = [&](double p) {
        const double q = sine ? p - kPi / 2 : p;
        return (2 * q + std::sin(2 * q)) / (4 * kPi);
      };
      const double a = 2 * kPi * b / nb, c = 2 * kPi * (b + 1) / nb;
      exp[std::size_t(b)] = n * (F(c) - F(a));
    }
    const auto r = test::chi2Test(obs, exp, n);
    EXPECT_GT(r.pValue, 0.01 / 2) << r.summary();
  }
}
