// Warping functions (sampling.h): the call-free sine and cosine against long-double
// references, and chi-square tests of the disc and cone warps against their densities.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "glint/optics/rng.h"
#include "glint/optics/sampling.h"
#include "test_util.h"

using namespace glint;
using namespace glint::optics;

namespace {

constexpr long double kPiL = 3.141592653589793238462643383279502884L;

// |got - want| in units of the double ulp at want (want computed in long double).
double ulps(double got, long double want) {
  const double w = double(want);
  const double ulp = std::nextafter(std::abs(w), std::numeric_limits<double>::infinity()) - std::abs(w);
  return double(std::abs((long double)got - want) / (long double)ulp);
}

}  // namespace

TEST(Sampling, SinCosQuarterPiMatchesTheLongDoubleValues) {
  double worstSin = 0, worstCos = 0;
  const int n = 2000001;
  for (int i = 0; i < n; ++i) {
    const double x = (kPi / 4.0) * (2.0 * i / (n - 1) - 1.0);
    const SinCos a = sinCosQuarterPi(x);
    if (x != 0) worstSin = std::max(worstSin, ulps(a.sin, std::sin((long double)x)));
    worstCos = std::max(worstCos, ulps(a.cos, std::cos((long double)x)));
  }
  EXPECT_EQ(sinCosQuarterPi(0.0).sin, 0.0);
  EXPECT_EQ(sinCosQuarterPi(0.0).cos, 1.0);
  // Below an ulp (0.81 and 0.76 measured; glibc's are 0.52 and 0.50).
  EXPECT_LE(worstSin, 1.0);
  EXPECT_LE(worstCos, 1.0);
}

TEST(Sampling, SinCosTurnsMatchesTheLongDoubleValuesOverAFullTurn) {
  // Relative to the larger of |sin| and |cos| (one of them is >= 1/sqrt 2): the absolute error
  // of the pair, in ulps of that size; the quadrant boundaries and the ends are included.
  double worst = 0;
  const int n = 4000000;
  auto check = [&](double u) {
    const SinCos a = sinCosTurns(u);
    const long double t = 2.0L * kPiL * (long double)u;
    const long double s = std::sin(t), c = std::cos(t);
    const double scale = std::nextafter(0.5, 1.0) - 0.5;  // an ulp of numbers in [0.5, 1)
    worst = std::max({worst, double(std::abs((long double)a.sin - s) / scale), double(std::abs((long double)a.cos - c) / scale)});
    EXPECT_NEAR(a.sin * a.sin + a.cos * a.cos, 1.0, 6.7e-16) << u;  // three ulps of 1
  };
  for (int i = 0; i <= n; ++i) check(double(i) / n);
  for (const double u : {0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0, std::nextafter(1.0, 0.0), std::nextafter(0.25, 0.0),
                         std::nextafter(0.125, 1.0), 1e-300})
    check(u);
  EXPECT_LE(worst, 2.0) << worst;
  // Exact where the quarter turns are.
  EXPECT_EQ(sinCosTurns(0.0).sin, 0.0);
  EXPECT_EQ(sinCosTurns(0.25).sin, 1.0);
  EXPECT_EQ(sinCosTurns(0.5).cos, -1.0);
  EXPECT_EQ(sinCosTurns(0.75).sin, -1.0);
}

TEST(Sampling, ConcentricDiscIsUniformChi2) {
  // Bins equal in area: 20 rings equal in r^2 by 24 sectors; density 1/pi on the unit disc.
  const int nr = 20, np = 24, n = 1000000;
  std::vector<double> obs(std::size_t(nr * np), 0.0), exp(obs.size(), double(n) / (nr * np));
  Rng rng(test::testSeed(), 7, 1);
  for (int i = 0; i < n; ++i) {
    const Vec2 p = sampleUniformDiscConcentric(rng.uniform(), rng.uniform());
    const double r2 = p.squaredNorm();
    ASSERT_LE(r2, 1.0 + 1e-15);
    double phi = std::atan2(p.y(), p.x());
    if (phi < 0) phi += 2 * kPi;
    const int ir = std::min(nr - 1, int(r2 * nr)), ip = std::min(np - 1, int(phi / (2 * kPi) * np));
    obs[std::size_t(ir * np + ip)] += 1;
  }
  const auto r = test::chi2Test(obs, exp, n);
  EXPECT_GT(r.pValue, 1e-3) << r.summary();
}

TEST(Sampling, UniformConeAndPowerCosineChi2) {
  for (const double cosMax : {0.2, 0.9, 0.999}) {
    const double alphaMax = std::acos(cosMax);
    test::DirectionBins bins{30, 36, alphaMax, [](const Vec3& w) { return w; }, [](const Vec3& w) { return w; }};
    const int n = 600000;
    std::vector<double> obs(30 * 36, 0.0);
    Rng rng(test::testSeed(), 8, std::uint64_t(cosMax * 1000));
    for (int i = 0; i < n; ++i) {
      const int k = bins.binOf(sampleUniformCone(rng.uniform(), rng.uniform(), cosMax));
      if (k >= 0) obs[std::size_t(k)] += 1;
    }
    const auto r = test::chi2Test(obs, bins.expected([&](const Vec3& w) { return w.z() >= cosMax ? uniformConePdf(cosMax) : 0.0; }, n, 8), n);
    EXPECT_GT(r.pValue, 1e-3) << "cosMax " << cosMax << ": " << r.summary();
  }
  for (const double k : {1.0, 7.5}) {
    test::DirectionBins bins{30, 36, kPi / 2, [](const Vec3& w) { return w; }, [](const Vec3& w) { return w; }};
    const int n = 600000;
    std::vector<double> obs(30 * 36, 0.0);
    Rng rng(test::testSeed(), 9, std::uint64_t(k * 10));
    for (int i = 0; i < n; ++i) {
      const int b = bins.binOf(samplePowerCosine(rng.uniform(), rng.uniform(), k));
      if (b >= 0) obs[std::size_t(b)] += 1;
    }
    const auto r = test::chi2Test(obs, bins.expected([&](const Vec3& w) { return powerCosinePdf(w.z(), k); }, n, 8), n);
    EXPECT_GT(r.pValue, 1e-3) << "k " << k << ": " << r.summary();
  }
}
