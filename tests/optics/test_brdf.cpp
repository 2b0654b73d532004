// BRDFs: chi-square of sample() against pdf(), white-furnace energy, reciprocity.
#include <gtest/gtest.h>

#include "glint/optics/brdf.h"
#include "glint/optics/rng.h"
#include "glint/optics/sampling.h"
#include "test_util.h"

using namespace glint;
using namespace glint::optics;

namespace {

Vec3 incident(double thetaDeg, double phiDeg = 30.0) {
  return sphericalDirection(std::cos(degToRad(thetaDeg)), degToRad(phiDeg));
}

// Chi-square of the sampled directions in the frame of the lobe axis.
test::Chi2Result chi2ForBrdf(const Brdf& b, const Vec3& wi, const Vec3& axis, double alphaMax, std::uint64_t stream) {
  const Frame f(axis);
  test::DirectionBins bins{40, 36, alphaMax, [f](const Vec3& w) { return f.toWorld(w); },
                           [f](const Vec3& w) { return f.toLocal(w); }};
  const int n = 1000000;
  std::vector<double> obs(40 * 36, 0.0);
  Rng rng(test::testSeed(), 2, stream);
  for (int i = 0; i < n; ++i) {
    const double u1 = rng.uniform(), u2 = rng.uniform();
    const auto s = sample(b, wi, u1, u2);
    if (!s) continue;
    EXPECT_NEAR(s->pdf, pdf(b, wi, s->wo), 1e-9 * s->pdf);
    // weight = f cos / pdf
    EXPECT_NEAR(s->weight, eval(b, wi, s->wo) * s->wo.z() / s->pdf, 1e-9 * std::max(1.0, s->weight));
    const int k = bins.binOf(s->wo);
    if (k >= 0) obs[static_cast<std::size_t>(k)] += 1;
  }
  const auto exp = bins.expected([&](const Vec3& w) { return pdf(b, wi, w); }, n, 12);
  return test::chi2Test(obs, exp, n);
}

// int f(wi, wo) cos(theta_o) dwo over the hemisphere, by quadrature in the frame of
// `axis` (alpha up to alphaMax holds all of the lobe).
double furnaceQuadrature(const Brdf& b, const Vec3& wi, const Vec3& axis, double alphaMax, int n = 1200) {
  const Frame f(axis);
  double s = 0.0;
  const double da = alphaMax / n, dp = 2 * kPi / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double a = (i + 0.5) * da, p = (j + 0.5) * dp;
      const Vec3 wo = f.toWorld(sphericalDirection(std::cos(a), p));
      if (wo.z() <= 0) continue;
      s += eval(b, wi, wo) * wo.z() * std::sin(a) * da * dp;
    }
  return s;
}

double furnaceMonteCarlo(const Brdf& b, const Vec3& wi, int n, std::uint64_t stream) {
  Rng rng(test::testSeed(), 3, stream);
  double s = 0.0;
  for (int i = 0; i < n; ++i) {
    const double u1 = rng.uniform(), u2 = rng.uniform();
    if (auto smp = sample(b, wi, u1, u2)) s += smp->weight;
  }
  return s / n;
}

}  // namespace

TEST(Brdf, LambertChi2) {
  int k = 0;
  for (double t : {0.0, 45.0, 85.0}) {
    const auto r = chi2ForBrdf(LambertBrdf{0.8}, incident(t), Vec3::UnitZ(), kPi / 2, static_cast<std::uint64_t>(k++));
    std::cout << "lambert theta_i=" << t << ": " << r.summary() << "\n";
    EXPECT_GT(r.pValue, 0.01 / 3) << r.summary();
  }
}

TEST(Brdf, PhongChi2) {
  int k = 10;
  for (double exponent : {1.0, 10.0, 200.0})
    for (double t : {0.0, 40.0, 80.0}) {
      const PhongBrdf b{0.9, exponent};
      const Vec3 wi = incident(t);
      // Lobe mass beyond alphaMax is below 1e-7 of the total.
      const double alphaMax = std::min(kPi / 2, std::acos(std::pow(1e-7, 1.0 / (exponent + 1.0))));
      const auto r = chi2ForBrdf(b, wi, reflectLocal(wi), alphaMax, static_cast<std::uint64_t>(k++));
      std::cout << "phong k=" << exponent << " theta_i=" << t << ": " << r.summary() << "\n";
      EXPECT_GT(r.pValue, 0.01 / 9) << r.summary();
    }
}

TEST(Brdf, ConeChi2) {
  int k = 30;
  for (double half : {5.0, 20.0, 41.88})
    for (double t : {0.0, 30.0, 75.0}) {
      const ConeBrdf b{0.7, degToRad(half)};
      const Vec3 wi = incident(t);
      const auto r = chi2ForBrdf(b, wi, reflectLocal(wi), degToRad(half), static_cast<std::uint64_t>(k++));
      std::cout << "cone a=" << half << " theta_i=" << t << ": " << r.summary() << "\n";
      EXPECT_GT(r.pValue, 0.01 / 9) << r.summary();
    }
}

TEST(Brdf, MirrorIsExactDelta) {
  // A delta lobe has no density to bin: check the sample exactly instead.
  const MirrorBrdf m{0.85};
  for (double t : {0.0, 33.0, 89.0}) {
    const Vec3 wi = incident(t, 123.0);
    const auto s = m.sample(wi, 0.3, 0.7);
    ASSERT_TRUE(s);
    EXPECT_TRUE(s->delta);
    EXPECT_NEAR((s->wo - Vec3(-wi.x(), -wi.y(), wi.z())).norm(), 0.0, 1e-15);
    EXPECT_DOUBLE_EQ(s->weight, 0.85);
    EXPECT_EQ(m.eval(wi, s->wo), 0.0);
  }
  EXPECT_FALSE(m.sample(Vec3(0, 0, -1), 0.5, 0.5));
}

TEST(Brdf, WhiteFurnace) {
  // Lambert and mirror reflect exactly rho; Phong exactly rho at normal incidence and less
  // otherwise; the cone exactly rho while the cone is above the horizon.
  for (double t : {0.0, 50.0, 85.0}) {
    const Vec3 wi = incident(t);
    EXPECT_TRUE(test::relNear(furnaceQuadrature(LambertBrdf{0.6}, wi, Vec3::UnitZ(), kPi / 2), 0.6, 1e-5));
    EXPECT_TRUE(test::relNear(furnaceMonteCarlo(MirrorBrdf{0.6}, wi, 10, 1), 0.6, 1e-12));
    EXPECT_TRUE(test::relNear(furnaceMonteCarlo(LambertBrdf{0.6}, wi, 1000, 2), 0.6, 1e-12));
  }
  for (double exponent : {1.0, 50.0}) {
    const PhongBrdf b{0.9, exponent};
    const Vec3 w0 = incident(0.0);
    const double q0 = furnaceQuadrature(b, w0, reflectLocal(w0), kPi / 2);
    EXPECT_TRUE(test::relNear(q0, 0.9, 1e-4)) << "normal incidence, k=" << exponent;
    for (double t : {30.0, 70.0}) {
      const Vec3 wi = incident(t);
      const double q = furnaceQuadrature(b, wi, reflectLocal(wi), kPi / 2);
      EXPECT_LE(q, 0.9 * (1 + 1e-6)) << "k=" << exponent << " theta=" << t;
      const double mc = furnaceMonteCarlo(b, wi, 400000, static_cast<std::uint64_t>(3 + t));
      EXPECT_NEAR(mc, q, 4e-3) << "sampler vs quadrature, k=" << exponent << " theta=" << t;
    }
  }
  for (double half : {10.0, 30.0}) {
    const ConeBrdf b{0.75, degToRad(half)};
    const Vec3 wi = incident(20.0);  // cone entirely above the horizon
    EXPECT_TRUE(test::relNear(furnaceQuadrature(b, wi, reflectLocal(wi), degToRad(half)), 0.75, 2e-4));
    EXPECT_TRUE(test::relNear(furnaceMonteCarlo(b, wi, 1000, 7), 0.75, 1e-12));
    // Grazing: part of the cone is below the horizon and absorbed.
    const Vec3 wg = incident(85.0);
    const double qg = furnaceQuadrature(b, wg, reflectLocal(wg), degToRad(half));
    EXPECT_LT(qg, 0.75);
    EXPECT_NEAR(furnaceMonteCarlo(b, wg, 400000, 8), qg, 3e-3);
  }
}

TEST(Brdf, Reciprocity) {
  Rng rng(test::testSeed(), 4, 0);
  const Brdf models[] = {LambertBrdf{0.5}, PhongBrdf{0.9, 7.0}, PhongBrdf{0.9, 80.0}};
  for (const auto& b : models)
    for (int i = 0; i < 2000; ++i) {
      const Vec3 a = sampleCosineHemisphere(rng.uniform(), rng.uniform());
      // Put some pairs near the Phong lobe so the test sees non-zero values.
      const Vec3 c = (i % 2) ? sampleCosineHemisphere(rng.uniform(), rng.uniform())
                             : Frame(reflectLocal(a)).toWorld(sampleUniformCone(rng.uniform(), rng.uniform(), 0.95));
      if (c.z() <= 0) continue;
      const double f1 = eval(b, a, c), f2 = eval(b, c, a);
      EXPECT_NEAR(f1, f2, 1e-12 * std::max(1.0, f1)) << toString(b);
    }
}

TEST(Brdf, ConeIsNotReciprocalByDesign) {
  // Uniform intensity over the cone means f = rho / (Omega cos theta_o): swapping wi and wo
  // changes f by cos(theta_i) / cos(theta_o). Documented in brdf.h; shown here.
  const ConeBrdf b{1.0, degToRad(10.0)};
  const Vec3 wi = incident(40.0, 0.0);
  const Vec3 wo = Frame(reflectLocal(wi)).toWorld(sphericalDirection(std::cos(degToRad(5.0)), 0.3));
  const double ratio = b.eval(wi, wo) / b.eval(wo, wi);
  EXPECT_NEAR(ratio, wi.z() / wo.z(), 1e-12);
}

TEST(Brdf, Chi2DetectsAWrongPdf) {
  // The test machinery must be able to fail: Phong samples with exponent 10 binned against
  // the pdf of exponent 11 are rejected.
  const Vec3 wi = incident(30.0);
  const Frame f(reflectLocal(wi));
  test::DirectionBins bins{40, 36, kPi / 2, [f](const Vec3& w) { return f.toWorld(w); },
                           [f](const Vec3& w) { return f.toLocal(w); }};
  const PhongBrdf drawn{0.9, 10.0}, claimed{0.9, 11.0};
  const int n = 1000000;
  std::vector<double> obs(40 * 36, 0.0);
  Rng rng(test::testSeed(), 5, 0);
  for (int i = 0; i < n; ++i) {
    const double u1 = rng.uniform(), u2 = rng.uniform();
    if (auto s = drawn.sample(wi, u1, u2))
      if (int k = bins.binOf(s->wo); k >= 0) obs[static_cast<std::size_t>(k)] += 1;
  }
  const auto r = test::chi2Test(obs, bins.expected([&](const Vec3& w) { return claimed.pdf(wi, w); }, n, 12), n);
  EXPECT_LT(r.pValue, 1e-6) << r.summary();
}
