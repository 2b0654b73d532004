#pragma once
// Test helpers: the seed (fixed, printed, overridable by GLINT_TEST_SEED), relative
// comparison that prints the relative error and the tolerance, and the chi-square
// goodness-of-fit machinery (Mitsuba's chi2 test, written afresh).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <vector>

#include "glint/optics/special.h"

namespace glint::test {

inline std::uint64_t testSeed() {
  static const std::uint64_t seed = [] {
    const char* e = std::getenv("GLINT_TEST_SEED");
    const std::uint64_t s = e ? std::strtoull(e, nullptr, 10) : 20261214ull;
    std::cout << "[glint] test seed " << s << " (override with GLINT_TEST_SEED)\n";
    return s;
  }();
  return seed;
}

// Composite Simpson of f over [a, b] with n (even) intervals.
inline double simpson(const std::function<double(double)>& f, double a, double b, int n) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += f(a + i * h) * (i % 2 ? 4 : 2);
  return s * h / 3;
}

inline ::testing::AssertionResult relNear(double got, double want, double tol) {
  const double rel = std::abs(got - want) / std::max(std::abs(want), 1e-300);
  if (rel <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "got " << got << ", want " << want << ": relative error " << rel
                                       << " > tolerance " << tol;
}

// Q(a, x), the regularised upper incomplete gamma function (tests/optics/test_special.cpp
// checks it against closed forms).
using glint::optics::gammaQ;

struct Chi2Result {
  double chi2 = 0.0;
  int dof = 0;
  double pValue = 0.0;
  double expectedTotal = 0.0;  // integral of the pdf over the binned domain
  std::string summary() const {
    return "chi2 = " + std::to_string(chi2) + ", dof = " + std::to_string(dof) + ", p = " + std::to_string(pValue) +
           ", pdf mass in domain = " + std::to_string(expectedTotal);
  }
};

// Pearson chi-square of observed counts against expected counts; bins whose expectation
// is below 5 are pooled (and the pooled bin is kept if it reaches 5). The extra
// "missing" category (samples the sampler rejected or that fell outside the bins) is
// compared with the pdf mass outside the bins.
inline Chi2Result chi2Test(const std::vector<double>& observed, const std::vector<double>& expected, double nSamples) {
  Chi2Result r;
  double pooledO = 0.0, pooledE = 0.0, sumO = 0.0, sumE = 0.0;
  for (std::size_t i = 0; i < observed.size(); ++i) {
    sumO += observed[i];
    sumE += expected[i];
    if (expected[i] < 5.0) {
      pooledO += observed[i];
      pooledE += expected[i];
      continue;
    }
    r.chi2 += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
    ++r.dof;
  }
  const double missO = nSamples - sumO, missE = nSamples - sumE;
  if (missE >= 5.0) {
    r.chi2 += (missO - missE) * (missO - missE) / missE;
    ++r.dof;
  } else {
    pooledO += missO;
    pooledE += std::max(0.0, missE);
  }
  if (pooledE >= 5.0) {
    r.chi2 += (pooledO - pooledE) * (pooledO - pooledE) / pooledE;
    ++r.dof;
  } else if (pooledO > 20.0 + 10.0 * pooledE) {
    r.chi2 += 1e30;  // samples where the pdf says there are none
  }
  r.dof -= 1;
  r.pValue = r.dof > 0 ? gammaQ(0.5 * r.dof, 0.5 * r.chi2) : 0.0;
  r.expectedTotal = sumE / nSamples;
  return r;
}

// Bins over directions in the frame of `axis` (given as a function mapping lobe-frame
// directions to world directions): alpha in [0, alphaMax] (nAlpha bins), phi in [0, 2 pi)
// (nPhi bins). Expected counts come from integrating `pdf` (world-direction solid-angle
// density) with `sub` x `sub` midpoint cells per bin.
struct DirectionBins {
  int nAlpha, nPhi;
  double alphaMax;
  std::function<Eigen::Vector3d(const Eigen::Vector3d&)> toWorld;
  std::function<Eigen::Vector3d(const Eigen::Vector3d&)> toLobe;

  int binOf(const Eigen::Vector3d& wWorld) const {
    const Eigen::Vector3d w = toLobe(wWorld);
    const double alpha = std::acos(std::clamp(w.z(), -1.0, 1.0));
    double phi = std::atan2(w.y(), w.x());
    if (phi < 0) phi += 2 * M_PI;
    if (alpha >= alphaMax) return -1;
    const int ia = std::min(nAlpha - 1, static_cast<int>(alpha / alphaMax * nAlpha));
    const int ip = std::min(nPhi - 1, static_cast<int>(phi / (2 * M_PI) * nPhi));
    return ia * nPhi + ip;
  }

  std::vector<double> expected(const std::function<double(const Eigen::Vector3d&)>& pdf, double n, int sub) const {
    std::vector<double> e(static_cast<std::size_t>(nAlpha * nPhi), 0.0);
    const double da = alphaMax / nAlpha, dp = 2 * M_PI / nPhi;
    for (int ia = 0; ia < nAlpha; ++ia)
      for (int ip = 0; ip < nPhi; ++ip) {
        double s = 0.0;
        for (int a = 0; a < sub; ++a)
          for (int b = 0; b < sub; ++b) {
            const double alpha = (ia + (a + 0.5) / sub) * da, phi = (ip + (b + 0.5) / sub) * dp;
            const Eigen::Vector3d w(std::sin(alpha) * std::cos(phi), std::sin(alpha) * std::sin(phi), std::cos(alpha));
            s += pdf(toWorld(w)) * std::sin(alpha);
          }
        e[static_cast<std::size_t>(ia * nPhi + ip)] = n * s * (da / sub) * (dp / sub);
      }
    return e;
  }
};

}  // namespace glint::test
