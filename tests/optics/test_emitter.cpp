// Emitter and receiver models: closed forms against quadrature, sampler against pdf (chi2).
#include <gtest/gtest.h>

#include "glint/optics/emitter.h"
#include "glint/optics/sampling.h"

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>
#include "glint/optics/pattern.h"
#include "glint/optics/receiver.h"
#include "glint/optics/rng.h"
#include "test_util.h"

using namespace glint;
using namespace glint::optics;

TEST(Emitter, TotalFluxMatchesQuadrature) {
  for (double m : {0.0, 1.0, 2.5, 20.0, 120.0})
    for (double cutoffDeg : {90.0, 60.0, 15.0}) {
      const EmitterModel e(0.7, m, degToRad(cutoffDeg), 0.0);
      // Phi = int I dOmega = 2 pi int_0^theta_c I0 cos^m(theta) sin(theta) dtheta
      const double q = 2 * kPi * test::simpson([&](double t) { return e.intensity(std::cos(t)) * std::sin(t); }, 0.0,
                                          degToRad(cutoffDeg) * (1 - 1e-15), 20000);
      EXPECT_TRUE(test::relNear(e.totalFlux_W(), q, 1e-8)) << "m=" << m << " cutoff=" << cutoffDeg;
    }
}

TEST(Emitter, HalfAngleGivesHalfIntensity) {
  for (double h : {5.0, 20.0, 45.0, 60.0, 85.0}) {
    const double m = EmitterModel::exponentFromHalfAngle(degToRad(h));
    const EmitterModel e(2.0, m, kPi / 2, 0.0);
    EXPECT_TRUE(test::relNear(e.intensity(std::cos(degToRad(h))), 1.0, 1e-12)) << "half angle " << h;
  }
  // 60 degrees: cos = 1/2, so m = 1 exactly (a Lambertian LED); 45: cos^2 = 1/2, m = 2.
  EXPECT_NEAR(EmitterModel::exponentFromHalfAngle(degToRad(60.0)), 1.0, 1e-12);
  EXPECT_NEAR(EmitterModel::exponentFromHalfAngle(degToRad(45.0)), 2.0, 1e-15);
  // Narrow beams against the series -ln cos t = t^2/2 + t^4/12 + t^6/45 (its next term is
  // 2e-17 of the sum at t = 2e-3 rad): ln(cos t) lost the digits of 1 - cos t (3e-7 relative
  // at 1e-3 deg) and was 0 below 1e-8 rad, m = -inf, which failed an internal check (exit 1).
  for (double h : {0.1, 1e-3, 1e-7, 1e-12}) {
    const double t = degToRad(h), series = t * t / 2 + std::pow(t, 4) / 12 + std::pow(t, 6) / 45;
    EXPECT_TRUE(test::relNear(EmitterModel::exponentFromHalfAngle(t), std::log(2.0) / series, 1e-13)) << "half angle " << h;
  }
}

TEST(Emitter, NothingBeyondCutoff) {
  const EmitterModel e(1.0, 3.0, degToRad(30.0), 0.0);
  EXPECT_EQ(e.intensity(std::cos(degToRad(30.1))), 0.0);
  EXPECT_GT(e.intensity(std::cos(degToRad(29.9))), 0.0);
  EXPECT_EQ(e.pdfDirection(std::cos(degToRad(31.0))), 0.0);
}

TEST(Emitter, SamplerChi2AgainstPdf) {
  const std::uint64_t seed = test::testSeed();
  int idx = 0;
  for (auto [m, cutoffDeg] : std::vector<std::pair<double, double>>{{0, 90}, {1, 90}, {4, 60}, {30, 90}, {2, 20}}) {
    const EmitterModel e(1.0, m, degToRad(cutoffDeg), 0.0);
    const double alphaMax = std::min(degToRad(cutoffDeg), std::acos(std::pow(1e-4, 1.0 / std::max(m, 1e-9))) + 0.2);
    test::DirectionBins bins{30, 24, std::min(alphaMax, kPi / 2), [](const Vec3& w) { return w; },
                             [](const Vec3& w) { return w; }};
    const int n = 400000;
    std::vector<double> obs(30 * 24, 0.0);
    Rng rng(seed, 0, static_cast<std::uint64_t>(idx++));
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
    std::cout << "emitter m=" << m << " cutoff=" << cutoffDeg << ": " << r.summary() << "\n";
    EXPECT_GT(r.pValue, 0.01 / 5) << r.summary();
  }
}

TEST(Emitter, DiscPointsUniformChi2) {
  const EmitterModel e(1.0, 1.0, kPi / 2, 0.002);
  Rng rng(test::testSeed(), 1, 0);
  const int nr = 10, np = 16, n = 200000;
  std::vector<double> obs(nr * np, 0.0), exp(nr * np, static_cast<double>(n) / (nr * np));
  for (int i = 0; i < n; ++i) {
    const Vec2 p = e.samplePoint(rng.uniform(), rng.uniform());
    const double r2 = p.squaredNorm() / (0.002 * 0.002);
    ASSERT_LE(r2, 1.0 + 1e-12);
    double phi = std::atan2(p.y(), p.x());
    if (phi < 0) phi += 2 * kPi;
    const int ir = std::min(nr - 1, static_cast<int>(r2 * nr)), ip = std::min(np - 1, static_cast<int>(phi / (2 * kPi) * np));
    obs[static_cast<std::size_t>(ir * np + ip)] += 1;
  }
  const auto r = test::chi2Test(obs, exp, n);
  EXPECT_GT(r.pValue, 0.01) << r.summary();
}

TEST(Receiver, ResponseAndPower) {
  const ReceiverModel r(2e-6, 2.0, degToRad(50.0), 0.5);
  EXPECT_DOUBLE_EQ(r.response(1.0), 1.0);
  EXPECT_NEAR(r.response(std::cos(degToRad(40.0))), std::pow(std::cos(degToRad(40.0)), 2.0), 1e-15);
  EXPECT_EQ(r.response(std::cos(degToRad(51.0))), 0.0);
  // P = responsivity * A * E * cos^n(phi)
  EXPECT_NEAR(r.power(3.0, 0.8), 0.5 * 2e-6 * 3.0 * 0.64, 1e-18);
  EXPECT_NEAR(r.radius_m(), std::sqrt(2e-6 / kPi), 1e-15);
}

// responseAsSource: a source whose intensity is the receiver's response, for cos^n with a
// cutoff, a datasheet table and two planes (the receiver side of the bidirectional estimator
// draws its directions from it); its pdf integrates to 1 over the hemisphere (midpoint
// quadrature), and its sampler follows that pdf, azimuth included (chi-square).
TEST(Receiver, ResponseAsSourceIsTheResponse) {
  std::vector<std::pair<double, double>> t0, t90;
  for (int a = 0; a <= 80; a += 5) {
    t0.push_back({double(a), std::pow(std::cos(degToRad(a)), 1.5)});
    t90.push_back({double(a), std::pow(std::cos(degToRad(a)), 7.0)});
  }
  const auto p0 = std::make_shared<const AngularPattern>(AngularPattern::fromTable(t0, "t0"));
  const auto p90 = std::make_shared<const AngularPattern>(AngularPattern::fromTable(t90, "t90"));
  const std::vector<ReceiverModel> receivers = {ReceiverModel(1e-6, 3.0, degToRad(60.0), 0.5), ReceiverModel(1e-6, p0, kPi / 2, 0.5),
                                                ReceiverModel(1e-6, p0, p90, degToRad(75.0), 0.5)};
  Rng rng(test::testSeed(), 7, 0);
  int idx = 0;
  for (const ReceiverModel& r : receivers) {
    const EmitterModel src = responseAsSource(r);
    for (int i = 0; i < 2000; ++i) {
      const double z = rng.uniform(), ph = 2 * kPi * rng.uniform(), s = std::sqrt(1 - z * z);
      const Vec3 d(s * std::cos(ph), s * std::sin(ph), z);
      EXPECT_NEAR(src.intensityLocal(d), r.responseLocal(d), 1e-14) << r.toString() << " at z " << z;
    }
    const int nt = 400, np = 400;
    double total = 0;
    for (int a = 0; a < nt; ++a)
      for (int b = 0; b < np; ++b) {
        const double th = (a + 0.5) * (kPi / 2) / nt, ph = (b + 0.5) * 2 * kPi / np;
        const Vec3 d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
        total += src.pdfDirectionLocal(d) * std::sin(th) * (kPi / 2 / nt) * (2 * kPi / np);
      }
    EXPECT_NEAR(total, 1.0, 2e-3) << r.toString();
    test::DirectionBins bins{24, 24, kPi / 2, [](const Vec3& w) { return w; }, [](const Vec3& w) { return w; }};
    const int n = 300000;
    std::vector<double> obs(24 * 24, 0.0);
    Rng draws(test::testSeed(), 8, static_cast<std::uint64_t>(idx++));
    for (int i = 0; i < n; ++i) {
      const auto smp = src.sampleDirection(draws.uniform(), draws.uniform());
      ASSERT_NEAR(smp.pdf, src.pdfDirectionLocal(smp.direction), 1e-9 * smp.pdf);
      const int bin = bins.binOf(smp.direction);
      if (bin >= 0) obs[static_cast<std::size_t>(bin)] += 1;
    }
    const auto exp = bins.expected([&](const Vec3& w) { return src.pdfDirectionLocal(w); }, n, 8);
    const auto res = test::chi2Test(obs, exp, n);
    std::cout << "response as source " << r.toString() << ": " << res.summary() << "\n";
    EXPECT_GT(res.pValue, 0.01 / 3) << res.summary();
  }
}

// The fast cosine power is std::pow's value, bit for bit, at the exponents it shortcuts (and
// is std::pow elsewhere): outputs do not change with it.
TEST(CosPower, EqualsStdPowBitForBit) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 1000000; ++i) {
    const double x = i < 8 ? std::vector<double>{0.0, 1.0, 1e-300, 5e-324, 0.5, 1e-160, 1e-155, 0.999999999999}[std::size_t(i)] : u(rng);
    for (const double y : {0.0, 1.0, 2.0, 3.0, 0.5, 1.5, 7.25}) {
      const double a = glint::optics::cosPower(x, y), b = std::pow(x, y);
      ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << x << "^" << y << ": " << a << " vs " << b;
    }
  }
}
