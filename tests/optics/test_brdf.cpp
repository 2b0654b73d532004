// BRDFs: chi-square of sample() against pdf(), white-furnace energy, reciprocity.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "glint/optics/brdf.h"
#include "glint/optics/error.h"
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
test::Chi2Result chi2ForBrdf(const Brdf& b, const Vec3& wi, const Vec3& axis, double alphaMax, std::uint64_t stream,
                             int sub = 12) {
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
  const auto exp = bins.expected([&](const Vec3& w) { return pdf(b, wi, w); }, n, sub);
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

// Measured and mixture BRDFs -----------------------------------------------------------------

namespace {

std::string tempFile(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("glint-brdf-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// The nine chi-square tests of measured tables (three tables x three incidences) at a
// family-wise level of 1 % (Bonferroni).
constexpr double kMeasuredChi2Level = 0.01 / 9;

MeasuredBrdf measured(const std::string& path) {
  auto t = MeasuredTable::load(path);
  return MeasuredBrdf{t, t->albedoNormal()};
}

MeasuredBrdf merlOf(const Brdf& analytic, const std::string& name) {
  const std::string path = tempFile(name);
  writeMerl(path, [&](const Vec3& wi, const Vec3& wo) { return eval(analytic, wi, wo); });
  return measured(path);
}

// A CSV table of `analytic` on a grid of `step` degrees (theta_in, theta_out) and 5 degrees
// (phi_diff), the brdf column written with 17 digits.
std::string csvOf(const Brdf& analytic, const std::string& name, double step) {
  const std::string path = tempFile(name);
  std::ofstream out(path);
  out << "# " << toString(analytic) << "\ntheta_in,theta_out,phi_diff,brdf\n";
  char buf[128];
  for (double ti = 0; ti <= 90 + 1e-9; ti += step)
    for (double to = 0; to <= 90 + 1e-9; to += step)
      for (double pd = 0; pd <= 180 + 1e-9; pd += 5) {
        const Vec3 wi = sphericalDirection(std::cos(degToRad(std::min(ti, 89.9))), 0.0);
        const Vec3 wo = sphericalDirection(std::cos(degToRad(std::min(to, 89.9))), degToRad(pd));
        std::snprintf(buf, sizeof buf, "%g,%g,%g,%.17g\n", ti, to, pd, eval(analytic, wi, wo));
        out << buf;
      }
  return path;
}

}  // namespace

TEST(MeasuredBrdf, MerlHalfDiffAnglesInvertTheLattice) {
  // merlDirections and halfDiffAngles are inverse maps (Rusinkiewicz 1998), and the lattice
  // pair is a reflection about the half vector.
  for (double th : {0.0, 0.3, 1.2})
    for (double td : {0.1, 0.7, 1.4})
      for (double pd : {-2.5, 0.0, 1.0, 3.0}) {
        Vec3 wi, wo;
        merlDirections(th, td, pd, wi, wo);
        double a, b, c;
        halfDiffAngles(wi, wo, a, b, c);
        EXPECT_NEAR(a, th, 1e-9);
        EXPECT_NEAR(b, td, 1e-9);
        if (th > 0) {
          EXPECT_NEAR(c, pd, 1e-9);
        }
        EXPECT_NEAR(wi.norm(), 1.0, 1e-12);
        EXPECT_NEAR(wo.norm(), 1.0, 1e-12);
        EXPECT_NEAR(wi.dot(wo), std::cos(2 * td), 1e-12);
      }
}

TEST(MeasuredBrdf, MerlWrittenFromLambertIsLambert) {
  const MeasuredBrdf m = merlOf(LambertBrdf{0.6}, "lambert.binary");
  Rng rng(test::testSeed(), 40, 0);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 wi = sampleCosineHemisphere(rng.uniform(), rng.uniform());
    const Vec3 wo = sampleCosineHemisphere(rng.uniform(), rng.uniform());
    ASSERT_NEAR(m.eval(wi, wo), 0.6 / kPi, 1e-7) << wi.transpose() << " / " << wo.transpose();
  }
  EXPECT_NEAR(m.reflectance, 0.6, 1e-6);
  for (double t : {0.0, 50.0, 85.0}) {
    EXPECT_NEAR(furnaceMonteCarlo(m, incident(t), 400000, 41), 0.6, 3e-3) << t;
    const auto r = chi2ForBrdf(m, incident(t), Vec3::UnitZ(), kPi / 2, 42 + std::uint64_t(t), 64);
    std::cout << "merl-lambert theta_i=" << t << ": " << r.summary() << "\n";
    EXPECT_GT(r.pValue, kMeasuredChi2Level) << r.summary();
  }
}

TEST(MeasuredBrdf, MerlWrittenFromPhongIsPhong) {
  const PhongBrdf phong{0.9, 10.0};
  const MeasuredBrdf m = merlOf(phong, "phong.binary");
  // Interpolation in MERL's index coordinates: near the lobe to ~1 %.
  Rng rng(test::testSeed(), 43, 0);
  double worst = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vec3 wi = sampleCosineHemisphere(rng.uniform(), rng.uniform());
    if (wi.z() < 0.2) continue;
    const Vec3 wo = Frame(reflectLocal(wi)).toWorld(sampleUniformCone(rng.uniform(), rng.uniform(), 0.9));
    if (wo.z() < 0.2) continue;
    const double f = phong.eval(wi, wo);
    worst = std::max(worst, std::abs(m.eval(wi, wo) - f) / phong.eval(wi, reflectLocal(wi)));
    // Reciprocity: exact in the half/difference parametrisation.
    EXPECT_NEAR(m.eval(wi, wo), m.eval(wo, wi), 1e-6 * m.eval(wi, wo) + 1e-12);
  }
  std::cout << "merl-phong: largest interpolation error " << worst << " of the lobe's peak\n";
  EXPECT_LT(worst, 0.02);
  int k = 50;
  for (double t : {0.0, 40.0, 75.0}) {
    const Vec3 wi = incident(t);
    const auto r = chi2ForBrdf(m, wi, reflectLocal(wi), kPi / 2, std::uint64_t(k++), 64);
    std::cout << "merl-phong theta_i=" << t << ": " << r.summary() << "\n";
    EXPECT_GT(r.pValue, kMeasuredChi2Level) << r.summary();
    EXPECT_NEAR(furnaceMonteCarlo(m, wi, 400000, std::uint64_t(k++)),
                furnaceQuadrature(phong, wi, reflectLocal(wi), kPi / 2, 600), 6e-3) << t;
  }
}

TEST(MeasuredBrdf, EnergyConservingTableReflectsEverything) {
  // White furnace: a Lambert table of albedo 1 reflects all of the light at every incidence
  // (the sampler's weights average to 1), in both formats.
  const MeasuredBrdf merl = merlOf(LambertBrdf{1.0}, "white.binary");
  const MeasuredBrdf csv = measured(csvOf(LambertBrdf{1.0}, "white.csv", 10.0));
  for (const MeasuredBrdf* m : {&merl, &csv}) {
    EXPECT_NEAR(m->table->albedoMax(), 1.0, 1e-6);
    for (double t : {0.0, 45.0, 80.0}) EXPECT_NEAR(furnaceMonteCarlo(*m, incident(t), 400000, 60), 1.0, 3e-3) << t;
  }
}

TEST(MeasuredBrdf, CsvTableIsInterpolatedAndSampled) {
  const PhongBrdf phong{0.8, 4.0};
  const MeasuredBrdf m = measured(csvOf(phong, "phong4.csv", 2.5));
  // At the grid nodes the table is the model.
  for (double ti : {0.0, 30.0, 60.0})
    for (double to : {10.0, 32.5, 85.0})
      for (double pd : {0.0, 90.0, 180.0}) {
        const Vec3 wi = sphericalDirection(std::cos(degToRad(ti)), 0.4);
        const Vec3 wo = sphericalDirection(std::cos(degToRad(to)), 0.4 + degToRad(pd));
        EXPECT_NEAR(m.eval(wi, wo), phong.eval(wi, wo), 1e-9 * phong.eval(wi, reflectLocal(wi))) << ti << " " << to << " " << pd;
      }
  Rng rng(test::testSeed(), 61, 0);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 a = sampleCosineHemisphere(rng.uniform(), rng.uniform());
    const Vec3 c = sampleCosineHemisphere(rng.uniform(), rng.uniform());
    EXPECT_NEAR(m.eval(a, c), m.eval(c, a), 1e-12) << "a table symmetric in theta_in/theta_out is reciprocal";
  }
  int k = 62;
  for (double t : {0.0, 45.0, 80.0}) {
    const Vec3 wi = incident(t);
    const auto r = chi2ForBrdf(m, wi, reflectLocal(wi), kPi / 2, std::uint64_t(k++), 64);
    std::cout << "csv-phong theta_i=" << t << ": " << r.summary() << "\n";
    EXPECT_GT(r.pValue, kMeasuredChi2Level) << r.summary();
  }
}

TEST(MeasuredBrdf, BadFilesNameTheFileAndRow) {
  auto message = [](const std::string& path) {
    try {
      MeasuredTable::load(path);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string bad = tempFile("bad.csv");
  std::ofstream(bad) << "theta_in,theta_out,phi_diff,brdf\n0,0,0,0.1\n0,0,90,x\n";
  EXPECT_NE(message(bad).find(bad + ":3: field 4 is not a number"), std::string::npos) << message(bad);
  std::ofstream(bad) << "theta_in,theta_out,phi_diff,brdf\n0,0,0,0.1\n0,95,0,0.1\n";
  EXPECT_NE(message(bad).find(bad + ":3: theta_out must be in [0, 90] degrees"), std::string::npos) << message(bad);
  std::ofstream(bad) << "theta_in,theta_out,phi_diff,brdf\n0,0,0,0.1\n0,10,0,-0.1\n";
  EXPECT_NE(message(bad).find(":3: brdf must be finite and >= 0"), std::string::npos) << message(bad);
  std::ofstream(bad) << "theta_in,theta_out,phi_diff,brdf\n0,0,0,0.1\n0,10,0,0.1\n10,0,0,0.1\n";
  EXPECT_NE(message(bad).find("do not form a full grid"), std::string::npos) << message(bad);
  std::ofstream(bad) << "theta_in,theta_out,brdf\n0,0,0.1\n";
  EXPECT_NE(message(bad).find("no column \"phi_diff\""), std::string::npos) << message(bad);
  const std::string merl = tempFile("short.binary");
  std::ofstream(merl, std::ios::binary) << "0123456789abcdef";
  EXPECT_NE(message(merl).find(merl + ": not a MERL .binary BRDF"), std::string::npos) << message(merl);
  EXPECT_NE(message(tempFile("x.brdf")).find("must be a MERL .binary file or a .csv table"), std::string::npos);
}

TEST(MixtureBrdf, SumOfLobesSampledByOneSampleMis) {
  const MixtureBrdf mix = MixtureBrdf::of({{0.5, LambertBrdf{0.6}}, {0.5, PhongBrdf{0.8, 20.0}}});
  EXPECT_NEAR(mix.reflectance, 0.7, 1e-15);
  int k = 70;
  for (double t : {0.0, 40.0, 80.0}) {
    const Vec3 wi = incident(t);
    const auto r = chi2ForBrdf(mix, wi, Vec3::UnitZ(), kPi / 2, std::uint64_t(k++), 24);
    std::cout << "mixture theta_i=" << t << ": " << r.summary() << "\n";
    EXPECT_GT(r.pValue, 0.01 / 3) << r.summary();
    const double q = 0.5 * 0.6 + 0.5 * furnaceQuadrature(PhongBrdf{0.8, 20.0}, wi, reflectLocal(wi), kPi / 2, 600);
    EXPECT_NEAR(furnaceMonteCarlo(mix, wi, 400000, std::uint64_t(k++)), q, 3e-3) << t;
  }
  EXPECT_NEAR(furnaceQuadrature(mix, incident(0), Vec3::UnitZ(), kPi / 2), 0.7, 2e-3);
  Rng rng(test::testSeed(), 71, 0);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 a = sampleCosineHemisphere(rng.uniform(), rng.uniform());
    const Vec3 c = Frame(reflectLocal(a)).toWorld(sampleUniformCone(rng.uniform(), rng.uniform(), 0.9));
    if (c.z() <= 0) continue;
    const double fac = mix.eval(a, c);
    EXPECT_NEAR(fac, mix.eval(c, a), 1e-12 * std::max(1.0, fac));
    const double fmix = 0.5 * 0.6 / kPi + 0.5 * PhongBrdf{0.8, 20.0}.eval(a, c);
    EXPECT_NEAR(fac, fmix, 1e-14);
  }
}
