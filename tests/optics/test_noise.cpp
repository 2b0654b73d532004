// The reading model's samplers against their pmf/pdf (chi-square) and its moments.
#include <gtest/gtest.h>

#include <map>

#include "glint/optics/noise.h"
#include "test_util.h"

using namespace glint;
using namespace glint::optics;

TEST(Noise, PoissonChi2) {
  int stream = 0;
  for (double lambda : {0.7, 3.0, 25.0, 31.0, 400.0, 1e6}) {
    Rng rng(test::testSeed(), 700, std::uint64_t(stream++));
    const int n = 200000;
    // Bins: every integer within 6 sigma of the mean (merged into ~100 equal-width groups).
    const double sd = std::sqrt(lambda);
    const long lo = std::max(0L, long(std::floor(lambda - 6 * sd))), hi = long(std::ceil(lambda + 6 * sd));
    const long width = std::max(1L, (hi - lo + 1) / 100);
    const long nb = (hi - lo + 1 + width - 1) / width;
    std::vector<double> obs(std::size_t(nb), 0.0), exp(std::size_t(nb), 0.0);
    for (int i = 0; i < n; ++i) {
      const double k = samplePoisson(rng, lambda);
      ASSERT_EQ(k, std::floor(k));
      if (k >= lo && k <= hi) obs[std::size_t((long(k) - lo) / width)] += 1;
    }
    for (long k = lo; k <= hi; ++k)
      exp[std::size_t((k - lo) / width)] += n * std::exp(-lambda + double(k) * std::log(lambda) - std::lgamma(double(k) + 1));
    const auto r = test::chi2Test(obs, exp, n);
    std::cout << "poisson lambda=" << lambda << ": " << r.summary() << "\n";
    EXPECT_GT(r.pValue, 0.01 / 6) << r.summary();
  }
}

// The log pmf against the direct form where that is accurate (small means), and against the
// Poisson distribution's own moments at means where the direct form is off by whole units:
// a Riemann sum over a grid of step about sqrt(lambda) / 64 (the pmf is smooth on that scale, and
// the sum of a smooth bell converges faster than any power of the step) must give total
// probability 1, mean lambda and variance lambda.
TEST(Noise, PoissonLogPmfIsAccurateAtAnyMean) {
  for (double lambda : {0.5, 3.0, 29.5, 30.0, 1000.0, 1e5}) {
    const double sd = std::sqrt(lambda);
    for (double k = std::max(0.0, std::floor(lambda - 8 * sd)); k <= lambda + 8 * sd + 20; k += 1) {
      const double direct = -lambda + k * std::log(lambda) - std::lgamma(k + 1.0);
      const double tol = 1e-15 * (std::abs(k * std::log(lambda)) + lambda + std::lgamma(k + 1.0)) + 1e-13;
      ASSERT_NEAR(optics::logPoissonPmf(k, lambda), direct, tol) << "lambda " << lambda << " k " << k;
    }
  }
  for (double lambda : {1e9, 1e12, 1e15, 1e17}) {
    // A power-of-two step on multiples of itself: every k of the grid is a double exactly
    // (their spacing is 16 at 1e17).
    const double sd = std::sqrt(lambda), step = std::exp2(std::floor(std::log2(sd / 64)));
    double p0 = 0, p1 = 0, p2 = 0;
    for (double k = std::floor((lambda - 12 * sd) / step) * step; k <= lambda + 12 * sd; k += step) {
      const double p = std::exp(optics::logPoissonPmf(k, lambda)) * step, z = (k - lambda) / sd;
      p0 += p, p1 += p * z, p2 += p * z * z;
    }
    EXPECT_NEAR(p0, 1.0, 1e-9) << lambda;
    EXPECT_NEAR(p1, 0.0, 1e-6) << lambda;  // the mean, in standard deviations
    EXPECT_NEAR(p2, 1.0, 1e-6) << lambda;  // the variance / lambda
  }
}

// PTRS at means a long integration on a bright aperture reaches (1e15 electrons: 1 mW for
// 0.3 s): chi-square against the normal law, which the Poisson law of such a mean matches to
// its skewness 1/sqrt(lambda) <= 3e-5, far below what 2e5 draws resolve; and the variance.
TEST(Noise, PoissonChi2AtHugeMeans) {
  int stream = 0;
  for (double lambda : {1e9, 1e12, 1e15, 1e17}) {
    Rng rng(test::testSeed(), 703, std::uint64_t(stream++));
    const int n = 200000, nb = 50;
    const double sd = std::sqrt(lambda);
    auto cdf = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
    std::vector<double> obs(nb, 0.0), exp(nb, 0.0);
    double s2 = 0;
    for (int i = 0; i < n; ++i) {
      const double z = (samplePoisson(rng, lambda) - lambda) / sd;
      s2 += z * z;
      if (z >= -5 && z < 5) obs[std::size_t((z + 5) / 10 * nb)] += 1;
    }
    for (int b = 0; b < nb; ++b) exp[std::size_t(b)] = n * (cdf(-5 + 10.0 * (b + 1) / nb) - cdf(-5 + 10.0 * b / nb));
    const auto r = test::chi2Test(obs, exp, n);
    std::cout << "poisson lambda=" << lambda << ": " << r.summary() << ", variance / lambda " << s2 / n << "\n";
    EXPECT_GT(r.pValue, 0.01 / 4) << "lambda " << lambda << ": " << r.summary();
    EXPECT_NEAR(s2 / n, 1.0, 5 * std::sqrt(2.0 / n)) << lambda;
  }
}

TEST(Noise, NormalChi2) {
  Rng rng(test::testSeed(), 701, 0);
  const int n = 400000, nb = 80;
  std::vector<double> obs(nb, 0.0), exp(nb, 0.0);
  auto cdf = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  for (int i = 0; i < n; ++i) {
    const double x = sampleStandardNormal(rng);
    if (x >= -4 && x < 4) obs[std::size_t((x + 4) / 8 * nb)] += 1;
  }
  for (int b = 0; b < nb; ++b) exp[std::size_t(b)] = n * (cdf(-4 + 8.0 * (b + 1) / nb) - cdf(-4 + 8.0 * b / nb));
  const auto r = test::chi2Test(obs, exp, n);
  EXPECT_GT(r.pValue, 0.01) << r.summary();
}

TEST(Noise, ReadingMomentsAndAdc) {
  NoiseModel m;
  m.integrationTime_s = 1e-4;
  m.photodiodeResponsivity_A_W = 0.5;
  m.ambientIrradiance_W_m2 = 2.0;
  m.readNoise_e = 50;
  const double P = 1e-9, A = 1e-6;
  Rng rng(test::testSeed(), 702, 0);
  const int n = 100000;
  double s = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = m.measure(rng, P, A, 1.0);
    s += x;
    s2 += x * x;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  // Background-subtracted: unbiased; variance = (N_sig + N_bg + read^2) (q / (R t))^2.
  const double q = kElementaryCharge_C, k = q / (0.5 * 1e-4);
  const double Nsig = 0.5 * P * 1e-4 / q, Nbg = 0.5 * 2.0 * A * 1e-4 / q;
  const double wantVar = (Nsig + Nbg + 50.0 * 50.0) * k * k;
  EXPECT_NEAR(mean, P, 5 * std::sqrt(wantVar / n));
  EXPECT_TRUE(test::relNear(var, wantVar, 0.02));
  EXPECT_TRUE(test::relNear(m.sigma(P, A, 1.0) * m.sigma(P, A, 1.0), wantVar, 1e-12));
  EXPECT_TRUE(test::relNear(m.sigma(-P, A, 1.0), m.sigma(0.0, A, 1.0), 0.0));
  // sigma scales with the receiver's responsivity as the reading does.
  EXPECT_TRUE(test::relNear(m.sigma(3 * P, A, 3.0), 3 * m.sigma(P, A, 1.0), 1e-12));
  // ADC: 8 bits over 4 nW, values clamp at 0 and full scale and fall on the levels.
  NoiseModel a;
  a.shot = false;
  a.adcBits = 8;
  a.adcFullScale_W = 4e-9;
  EXPECT_DOUBLE_EQ(a.measure(rng, 1e-9, A, 1.0), std::round(1e-9 / 4e-9 * 255) / 255 * 4e-9);
  EXPECT_DOUBLE_EQ(a.measure(rng, 9e-9, A, 1.0), 4e-9);
  EXPECT_DOUBLE_EQ(a.measure(rng, -1e-9, A, 1.0), 0.0);
  // With noise over several steps, the quantised reading's variance is sigma's: the noise's
  // plus step^2 / 12.
  NoiseModel adc = m;
  adc.adcBits = 8;
  adc.adcFullScale_W = 4e-9;
  double t = 0, t2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = adc.measure(rng, 2e-9, A, 1.0);
    t += x, t2 += x * x;
  }
  const double qVar = t2 / n - (t / n) * (t / n), step = 4e-9 / 255;
  EXPECT_GT(m.sigma(2e-9, A, 1.0), 3 * step);
  EXPECT_TRUE(test::relNear(adc.sigma(2e-9, A, 1.0) * adc.sigma(2e-9, A, 1.0), m.sigma(2e-9, A, 1.0) * m.sigma(2e-9, A, 1.0) + step * step / 12, 1e-12));
  EXPECT_TRUE(test::relNear(qVar, adc.sigma(2e-9, A, 1.0) * adc.sigma(2e-9, A, 1.0), 0.03)) << qVar;
}

// At the corners of the [noise] ranges (docs/errors.md, E-SCENE-MAGNITUDE-NOISE), for powers
// up to 1e224 W (the largest gain at the nearest allowed distance), the electron count and the
// reading stay finite; only a receiver responsivity far below 1 besides can overflow them
// (raytrace::noisyReading says so: Sweep.ANoisyReadingThatOverflowsIsAnInputError).
TEST(Noise, ReadingsAreFiniteAtTheCornersOfTheScenesRanges) {
  NoiseModel big;
  big.integrationTime_s = 1e9;
  big.photodiodeResponsivity_A_W = 1e30;
  big.ambientIrradiance_W_m2 = 1e30;
  big.darkCurrent_A = 1e30;
  big.readNoise_e = 1e30;
  NoiseModel small;
  small.integrationTime_s = 1e-15;
  small.photodiodeResponsivity_A_W = 1e-30;
  Rng rng(test::testSeed(), 704, 0);
  for (const NoiseModel& m : {big, small})
    for (const double P : {1e224, 1.0, 1e-300})
      for (const double A : {1e-24, 1e12})
        for (const double resp : {1.0, 1e30}) {
          const double x = m.measure(rng, P, A, resp);
          EXPECT_TRUE(std::isfinite(x)) << "t " << m.integrationTime_s << " P " << P << " A " << A << " responsivity " << resp;
        }
  const double k = samplePoisson(rng, 6e281);
  EXPECT_TRUE(std::isfinite(k));
  EXPECT_NEAR(k / 6e281, 1.0, 1e-12);
}
