// The localisers on ideal data (noise-free recovery), degenerate and inadmissible input,
// and maximum likelihood against the Cramer-Rao bound.
#include <gtest/gtest.h>

#include "common.h"
#include "glint/localizer/crlb.h"
#include "glint/localizer/frame.h"
#include "glint/optics/special.h"

#include <Eigen/Geometry>

using namespace glint;
using namespace glint::localizer;

namespace {

double gaussian(optics::Rng& rng) {
  // Box-Muller on our own uniforms.
  const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
}

// A random planar layout of n sensors in a 10 cm square, at least 1.5 cm apart, no three
// nearly collinear.
Array randomLayout(optics::Rng& rng, int n) {
  for (;;) {
    std::vector<Vec3> pts;
    while (int(pts.size()) < n) {
      const Vec3 p(0.1 * rng.uniform(), 0.1 * rng.uniform(), 0.0);
      bool ok = true;
      for (const auto& q : pts) ok = ok && (p - q).norm() > 0.015;
      if (ok) pts.push_back(p);
    }
    bool good = true;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        for (int k = j + 1; k < n; ++k) {
          const Vec3 u = pts[std::size_t(j)] - pts[std::size_t(i)], v = pts[std::size_t(k)] - pts[std::size_t(i)];
          if (u.cross(v).norm() < 0.05 * std::max(u.squaredNorm(), v.squaredNorm())) good = false;
        }
    if (good) return test::colocated(pts);
  }
}

}  // namespace

TEST(Methods, NoiseFreeRecoveryUnknownGain) {
  optics::Rng rng(test::testSeed(), 200, 0);
  std::vector<double> worst(methods().size(), 0.0);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 4 + trial % 5;
    const Array a = randomLayout(rng, n);
    const Vec3 p(-0.02 + 0.14 * rng.uniform(), -0.02 + 0.14 * rng.uniform(), 0.01 + 0.07 * rng.uniform());
    const double gain = std::exp(std::log(1e-3) + std::log(1e6) * rng.uniform());
    const Measurements m = test::idealMeasurements(a, p, gain);
    const double diam = a.diameter();
    for (std::size_t k = 0; k < methods().size(); ++k) {
      const auto& meth = methods()[k];
      const Estimate e = meth.run(a, m, Options{});
      ASSERT_EQ(e.status, Status::Ok) << meth.name << " trial " << trial << " n=" << n << " p=" << toString(p) << ": " << e.note;
      const double err = (e.position - p).norm() / diam;
      worst[k] = std::max(worst[k], err);
      EXPECT_LT(err, meth.name == "ml" ? 1e-9 : 1e-6) << meth.name << " trial " << trial << " p=" << toString(p);
      EXPECT_TRUE(test::relNear(e.scale, gain, meth.name == "ml" ? 1e-8 : 1e-5)) << meth.name;
    }
  }
  for (std::size_t k = 0; k < methods().size(); ++k)
    std::cout << methods()[k].name << ": worst relative error " << worst[k] << "\n";
}

TEST(Methods, NoiseFreeProductModelMlOnly) {
  optics::Rng rng(test::testSeed(), 201, 0);
  for (int trial = 0; trial < 30; ++trial) {
    const Array a = randomLayout(rng, 4 + trial % 5);
    const Vec3 p(0.1 * rng.uniform(), 0.1 * rng.uniform(), 0.01 + 0.07 * rng.uniform());
    const double gain = std::exp(std::log(1e-6) + std::log(1e3) * rng.uniform());
    const Measurements m = test::idealMeasurements(a, p, gain, ForwardModel::Product);
    Options o;
    o.model = ForwardModel::Product;
    const Estimate e = locateMaximumLikelihood(a, m, o);
    ASSERT_EQ(e.status, Status::Ok) << e.note;
    EXPECT_LT((e.position - p).norm() / a.diameter(), 1e-9) << "trial " << trial;
  }
}

TEST(Methods, KnownGainThreeSensors) {
  const Array a = test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}});
  const Vec3 p(0.05, 0.04, 0.03);
  const Measurements m = test::idealMeasurements(a, p, 2.0);
  Options o;
  o.gain = 2.0;
  for (auto f : {&locateSpheroid, &locateSphere, &locateHanebeck, &locateTrilateration, &locateMaximumLikelihood}) {
    const Estimate e = f(a, m, o);
    ASSERT_EQ(e.status, Status::Ok) << e.note;
    EXPECT_LT((e.position - p).norm(), 1e-12);
  }
  // Without the gain three sensors cannot fix it (000 Section VIII).
  EXPECT_EQ(locateSpheroid(a, m, Options{}).status, Status::Insufficient);
  EXPECT_EQ(locateSphere(a, m, Options{}).status, Status::Insufficient);
  EXPECT_EQ(locateTrilateration(a, m, Options{}).status, Status::Insufficient);
  EXPECT_EQ(locateHanebeck(a, m, Options{}).status, Status::Insufficient);
}

TEST(Methods, DegenerateGeometry) {
  const Vec3 p(0.05, 0.05, 0.03);
  // Collinear sensors.
  const Array line = test::colocated({{0, 0, 0}, {0.03, 0, 0}, {0.06, 0, 0}, {0.1, 0, 0}});
  for (const auto& meth : methods()) {
    const Estimate e = meth.run(line, test::idealMeasurements(line, p, 1.0), Options{});
    if (meth.name == "ml") continue;  // ml has no closed-form start; it may still fit the mirror-symmetric family
    EXPECT_EQ(e.status, Status::Degenerate) << meth.name << ": " << e.note;
    EXPECT_TRUE(std::isfinite(e.position.norm()));
  }
  // An exact square: all four circumcentres coincide (000 Section IX.A).
  const Array square = test::colocated({{0, 0, 0}, {0.1, 0, 0}, {0.1, 0.1, 0}, {0, 0.1, 0}});
  const Measurements ms = test::idealMeasurements(square, p + Vec3(0.01, -0.02, 0), 1.0);
  EXPECT_EQ(locateSpheroid(square, ms, Options{}).status, Status::Degenerate);
  EXPECT_EQ(locateSphere(square, ms, Options{}).status, Status::Degenerate);
}

TEST(Methods, InadmissibleMeasurements) {
  // Readings no point can produce. Cross pairs: F1F2 and F3F4 three times longer than the
  // others, so every triangle breaks the triangle inequality (a_k < 0) for any gain. Self
  // pairs: F4's range 100 times the others', so at most one triangle is real at any gain.
  const Array a = test::mouse4();
  Measurements m(4);
  for (int e = 0; e < 4; ++e)
    for (int r = 0; r < 4; ++r) {
      double w = 1.0;
      if ((e == 0 && r == 1) || (e == 1 && r == 0) || (e == 2 && r == 3) || (e == 3 && r == 2)) w = 3.0;
      if (e == r) w = (e == 3) ? 100.0 : 1.0;
      m.power(e, r) = 1.0 / (w * w);
    }
  Options known;
  known.gain = 1.0;
  for (auto f : {&locateSpheroid, &locateSphere}) {
    const Estimate u = f(a, m, Options{});
    EXPECT_EQ(u.status, Status::Inadmissible) << u.note;
    const Estimate k = f(a, m, known);
    EXPECT_EQ(k.status, Status::Inadmissible) << k.note;
    EXPECT_TRUE(std::isfinite(u.position.norm()) && std::isfinite(k.position.norm()));
  }
  // Known gain 1 with ranges of 0.5 m against sensors 1e-1 m apart: the self-pair spheres of
  // radius 0.5 m and 50 m cannot meet.
  EXPECT_EQ(locateTrilateration(a, m, known).status, Status::Inadmissible);
}

TEST(Methods, MissingReadingsGiveInsufficient) {
  const Array a = test::mouse4();
  Measurements m(4);  // all NaN
  for (const auto& meth : methods()) {
    const Estimate e = meth.run(a, m, Options{});
    EXPECT_EQ(e.status, Status::Insufficient) << meth.name << ": " << statusName(e.status) << " " << e.note;
  }
}

TEST(Methods, MaximumLikelihoodAttainsTheCramerRaoBound) {
  // 500 trials at 0.1 % relative noise on the powers, unknown gain: the RMS position error of
  // ml is within 10 % of sqrt(trace(CRLB)).
  struct Case { Array a; Vec3 p; } cases[] = {
      {test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}}), {0.05, 0.04, 0.03}},
      {test::colocated({{0.0, 0.0, 0}, {0.08, 0.01, 0}, {0.1, 0.07, 0}, {0.05, 0.11, 0}, {-0.01, 0.07, 0}}), {0.04, 0.05, 0.05}},
      {test::colocated({{0.0, 0.0, 0}, {0.05, -0.01, 0}, {0.1, 0.01, 0}, {0.11, 0.06, 0}, {0.04, 0.08, 0}, {-0.02, 0.05, 0}}),
       {0.06, 0.03, 0.04}}};
  const double rel = 1e-3, gain = 3.0;
  int c = 0;
  for (const auto& cs : cases) {
    optics::Rng rng(test::testSeed(), 300, std::uint64_t(c++));
    const Measurements clean = test::idealMeasurements(cs.a, cs.p, gain);
    NoiseModel nm;
    nm.rel = rel;
    const Crlb bound = cramerRao(cs.a, cs.p, ForwardModel::Sum, gain, nm, true);
    ASSERT_TRUE(bound.ok);
    Options o;
    o.noise = nm;
    double sse = 0;
    const int trials = 500;
    for (int t = 0; t < trials; ++t) {
      Measurements m = clean;
      for (Eigen::Index e = 0; e < m.power.rows(); ++e)
        for (Eigen::Index r = 0; r < m.power.cols(); ++r) m.power(e, r) *= 1 + rel * gaussian(rng);
      const Estimate est = locateMaximumLikelihood(cs.a, m, o);
      ASSERT_EQ(est.status, Status::Ok) << est.note;
      sse += (est.position - cs.p).squaredNorm();
    }
    const double rms = std::sqrt(sse / trials);
    std::cout << "layout " << c << ": ml RMS error " << rms << " m, CRLB sqrt(trace) " << bound.sqrtTrace
              << " m, ratio " << rms / bound.sqrtTrace << ", GDOP " << bound.gdop << "\n";
    EXPECT_NEAR(rms / bound.sqrtTrace, 1.0, 0.10);
  }
}

TEST(Methods, MlsGoodnessOfFitIsUniformUnderItsModelAndSmallOffIt) {
  // Readings of the sum model with Gaussian noise of the standard errors they carry: the
  // minimised sum of squared normalised residuals is chi^2 with readings - unknowns degrees of
  // freedom (to first order in the noise), so fitP is uniform. Readings of the product model
  // fitted with the sum model: fitP ~ 0. No standard errors (the 1 % default): no fitP.
  const Array a = test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}});
  const Vec3 p(0.05, 0.04, 0.03);
  const double rel = 1e-3, gain = 3.0;
  optics::Rng rng(test::testSeed(), 310, 0);
  const Measurements clean = test::idealMeasurements(a, p, gain);
  const int trials = 2000;
  int below[3] = {0, 0, 0};  // fitP < 0.05, 0.5, 0.95
  for (int t = 0; t < trials; ++t) {
    Measurements m = clean;
    for (Eigen::Index e = 0; e < m.power.rows(); ++e)
      for (Eigen::Index r = 0; r < m.power.cols(); ++r)
        m.stderr_(e, r) = rel * clean.power(e, r), m.power(e, r) += m.stderr_(e, r) * gaussian(rng);
    const Estimate est = locateMaximumLikelihood(a, m, Options{});
    ASSERT_EQ(est.status, Status::Ok) << est.note;
    ASSERT_TRUE(std::isfinite(est.fitP));
    const double chi2 = 16 * est.residual * est.residual;  // 16 readings, 4 unknowns
    EXPECT_NEAR(est.fitP, optics::chiSquareSurvival(chi2, 12), 1e-12);
    below[0] += est.fitP < 0.05, below[1] += est.fitP < 0.5, below[2] += est.fitP < 0.95;
  }
  const double q[3] = {0.05, 0.5, 0.95};
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(double(below[k]) / trials, q[k], 4 * std::sqrt(q[k] * (1 - q[k]) / trials)) << "P(fitP < " << q[k] << ")";
  // Off the model.
  Measurements prod = test::idealMeasurements(a, p, gain, ForwardModel::Product);
  for (Eigen::Index e = 0; e < 4; ++e)
    for (Eigen::Index r = 0; r < 4; ++r) prod.stderr_(e, r) = 0.01 * prod.power(e, r);
  const Estimate off = locateMaximumLikelihood(a, prod, Options{});
  ASSERT_EQ(off.status, Status::Ok) << off.note;
  EXPECT_LT(off.fitP, 1e-6);
  // The 1 % default, and an exactly determined fit (four readings, four unknowns).
  EXPECT_TRUE(std::isnan(locateMaximumLikelihood(a, clean, Options{}).fitP));
  Measurements four = prod;
  for (Eigen::Index k = 4; k < 16; ++k) four.power(k / 4, k % 4) = std::nan("");
  const Estimate exact = locateMaximumLikelihood(a, four, Options{});
  EXPECT_TRUE(std::isnan(exact.fitP)) << exact.fitP;
}

TEST(Methods, MlCovarianceIsTheFisherBound) {
  // On noise-free data the ml covariance is the CRLB at the truth (same Fisher matrix).
  const Array a = test::mouse4();
  const Vec3 p(5, 4, 3);
  NoiseModel nm;
  nm.rel = 0.01;
  Options o;
  o.noise = nm;
  const Estimate e = locateMaximumLikelihood(a, test::idealMeasurements(a, p, 1.0), o);
  ASSERT_EQ(e.status, Status::Ok);
  ASSERT_TRUE(e.covariance.has_value());
  const Crlb c = cramerRao(a, p, ForwardModel::Sum, 1.0, nm, true);
  EXPECT_LT((*e.covariance - c.cov).norm(), 1e-6 * c.cov.norm());
}

TEST(Crlb, KnownGainIsTighterAndSchurComplementHolds) {
  const Array a = test::mouse4();
  const Vec3 p(5, 4, 3);
  NoiseModel nm;
  nm.rel = 0.01;
  const Crlb unknown = cramerRao(a, p, ForwardModel::Sum, 1.0, nm, true);
  const Crlb known = cramerRao(a, p, ForwardModel::Sum, 1.0, nm, false);
  ASSERT_TRUE(unknown.ok && known.ok);
  EXPECT_LT(known.sqrtTrace, unknown.sqrtTrace);
  // Absolute noise scales the bound linearly.
  NoiseModel a1, a2;
  a1.abs = 1e-6;
  a2.abs = 2e-6;
  EXPECT_TRUE(test::relNear(cramerRao(a, p, ForwardModel::Sum, 1.0, a2, true).sqrtTrace,
                            2 * cramerRao(a, p, ForwardModel::Sum, 1.0, a1, true).sqrtTrace, 1e-10));
}

TEST(Crlb, TheBoundScalesWithTheNoiseAtAnyLevel) {
  // The bound is linear in sigma (F scales as 1 / sigma^2) at any noise level a double can
  // hold: at rel = 1e-155 the squares of the Jacobian's entries overflowed and the Fisher matrix
  // was called rank-deficient; at abs = 1e-320 W, 1 / sigma was infinite.
  const Array a = test::mouse4();
  const Vec3 p(5, 4, 3);
  for (const bool unknownGain : {true, false}) {
    NoiseModel one;
    one.rel = 1.0;
    const Crlb ref = cramerRao(a, p, ForwardModel::Sum, 1.0, one, unknownGain);
    ASSERT_TRUE(ref.ok) << ref.note;
    for (const double rel : {1e-160, 1e-155, 1e-100, 0.01, 1e100, 1e150}) {
      NoiseModel nm;
      nm.rel = rel;
      const Crlb c = cramerRao(a, p, ForwardModel::Sum, 1.0, nm, unknownGain);
      ASSERT_TRUE(c.ok) << "rel " << rel << ": " << c.note;
      EXPECT_NEAR(c.sqrtTrace / (rel * ref.sqrtTrace), 1.0, 1e-12) << "rel " << rel;
      if (rel >= 1e-100) {
        EXPECT_NEAR(c.cov(0, 0) / (rel * rel * ref.cov(0, 0)), 1.0, 1e-12) << "rel " << rel;
      }
    }
    NoiseModel abs1, tiny;
    abs1.abs = 1.0;
    tiny.abs = 1e-200;
    const Crlb c1 = cramerRao(a, p, ForwardModel::Sum, 1.0, abs1, unknownGain);
    const Crlb ct = cramerRao(a, p, ForwardModel::Sum, 1.0, tiny, unknownGain);
    ASSERT_TRUE(ct.ok) << ct.note;
    EXPECT_NEAR(ct.sqrtTrace / (1e-200 * c1.sqrtTrace), 1.0, 1e-12);
    // A covariance beyond the doubles is said to be, not called singular.
    NoiseModel huge;
    huge.abs = 1e200;
    const Crlb ch = cramerRao(a, p, ForwardModel::Sum, 1.0, huge, unknownGain);
    EXPECT_FALSE(ch.ok);
    EXPECT_EQ(ch.note.find("singular"), std::string::npos) << ch.note;
  }
}

TEST(Methods, TiltedAndShiftedArray) {
  // The closed forms work in the array's plane frame: a tilted, shifted array gives the same
  // recovery (the object on the side the plane's normal points to, here +z of the tilt).
  optics::Rng rng(test::testSeed(), 202, 0);
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.4, Vec3(1, 2, 0.5).normalized()) * Eigen::AngleAxisd(0.2, Vec3::UnitZ())).toRotationMatrix();
  const Vec3 shift(0.3, -0.2, 0.15);
  for (int trial = 0; trial < 10; ++trial) {
    Array a = randomLayout(rng, 4 + trial % 4);
    for (auto* v : {&a.emitters, &a.receivers})
      for (auto& p : *v) p = R * p + shift;
    const Vec3 pLocal(0.1 * rng.uniform(), 0.1 * rng.uniform(), 0.02 + 0.05 * rng.uniform());
    const Vec3 p = R * pLocal + shift;
    const Measurements m = test::idealMeasurements(a, p, 0.5);
    for (const auto& meth : methods()) {
      const Estimate e = meth.run(a, m, Options{});
      ASSERT_EQ(e.status, Status::Ok) << meth.name << ": " << e.note;
      EXPECT_LT((e.position - p).norm() / a.diameter(), 1e-6) << meth.name << " trial " << trial;
    }
  }
}

TEST(Methods, UnknownGainOfAnyMagnitude) {
  // With the gain unknown the estimate must not depend on the unit of the powers: real
  // photodiode readings are nanowatts (found by the gap study: the rank tests of hanebeck
  // and trilateration once saw the gain column's 1/P scale and called the system degenerate).
  const Array a = test::mouse4();
  const Vec3 p(5.2, 4.1, 3.3);
  for (const auto& meth : methods()) {
    const Estimate ref = meth.run(a, test::idealMeasurements(a, p, 1.0), Options{});
    ASSERT_EQ(ref.status, Status::Ok) << meth.name;
    for (double g : {1e-14, 1e-8, 1e6, 1e12}) {
      const Estimate e = meth.run(a, test::idealMeasurements(a, p, g), Options{});
      ASSERT_EQ(e.status, Status::Ok) << meth.name << " gain " << g << ": " << e.note;
      EXPECT_LT((e.position - p).norm(), 1e-8) << meth.name << " gain " << g;
      EXPECT_NEAR(e.scale / g, 1.0, 1e-8) << meth.name << " gain " << g;
    }
  }
}

TEST(Methods, ExtremeReadingsNeverCrash) {
  // The input fuzz_localizers found (tests/fuzz/corpus/localizers/crash-selig-eigensolver.bin):
  // finite readings from 1e-283 to 3e204 overflowed selig's matrix and its generalised
  // eigensolver failed; every method must answer with a status instead.
  const Array a = test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}});
  const double v[16] = {147.05882352941174, 117.58122428922513, 84.08411633248214, 87.66237665113759, 117.58122428922512,
                        96.15384615384619, 3.043856828797679e+179, 9.770966978995976e-283, -3.1947071647212225e+204,
                        3.043856829850338e+179, 3.1268741225710706e-261, -3.151516834426477e-50, 5.054823113756704e+184,
                        9.770966978995955e-283, -3.1515168344264756e-50, 3.2307637870456755e-94};
  Measurements m(4);
  for (int k = 0; k < 16; ++k) m.power(k / 4, k % 4) = v[k];
  for (const auto& meth : methods()) {
    const Estimate e = meth.run(a, m, Options{});
    if (e.status == Status::Ok) {
      EXPECT_TRUE(e.position.allFinite()) << meth.name;
    }
  }
}

TEST(Methods, ReadingsOfAnyScaleLocateThePointTheyLocateAtOne) {
  // P = g f(p) (000 eqs. 1, 2): readings scaled by any factor locate the same point, with the
  // gain scaled by it. Near the ends of the doubles the closed forms' squares overflow: at
  // 1e300 spheroid and sphere answered `ok` 10 mm from the point; at 1e-300 most methods
  // gave up.
  const Array a = test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}});
  const Vec3 p(0.05, 0.04, 0.03);
  for (const double g : {1e-300, std::ldexp(1.0, -1000), 1e-250, 1e-3, 1e250, 1e300, std::ldexp(1.0, 1000)}) {
    Measurements m = test::idealMeasurements(a, p, g);
    m.stderr_ = 0.01 * m.power;  // the weights scale with the readings
    for (const bool known : {false, true}) {
      Options o;
      if (known) o.gain = g;
      for (const auto& meth : methods()) {
        const Estimate e = meth.locate(a, m, o);
        ASSERT_EQ(e.status, Status::Ok) << meth.name << " gain " << g << (known ? " known" : "") << ": " << e.note;
        EXPECT_LT((e.position - p).norm(), 1e-9) << meth.name << " gain " << g << (known ? " known" : "");
        EXPECT_NEAR(e.scale / g, 1.0, 1e-8) << meth.name << " gain " << g;
      }
    }
    Options abs;  // an absolute noise is in the readings' unit
    abs.noise = NoiseModel{0.0, 0.01 * g};
    const Estimate e = findMethod("ml")->locate(a, m, abs);
    ASSERT_EQ(e.status, Status::Ok) << "ml, noise abs, gain " << g << ": " << e.note;
    EXPECT_LT((e.position - p).norm(), 1e-9) << "ml, noise abs, gain " << g;
  }
}

TEST(Methods, ArraysOfAnySizeLocateToTheSameRelativeAccuracy) {
  // The ideal models have no length scale of their own: 000's layout shrunk to a chip (0.3 um
  // across) or grown to a hall locates its point to the same relative accuracy. Selig's
  // pentaspherical coordinates mix lengths, their squares and ones; in metres they lost
  // accuracy at small sizes (2e-8 of the size at 1e-5 of 000's layout, 1e-14 elsewhere), and
  // their tolerances had a length scale (the admissible z^2 < 0).
  const std::vector<Vec3> layout = {{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}};
  const Vec3 p0(0.05, 0.04, 0.03);
  auto scaled = [&](double f) {
    std::vector<Vec3> pts;
    for (const Vec3& q : layout) pts.push_back(f * q);
    return test::colocated(pts);
  };
  for (const double f : {1e-5, std::ldexp(1.0, -10), 0.37, 1.0, 1e3, 1e5}) {
    const Array a = scaled(f);
    const Measurements m = test::idealMeasurements(a, f * p0, 1.0);
    for (const bool known : {false, true}) {
      Options o;
      if (known) o.gain = 1.0;
      for (const auto& meth : methods()) {
        const Estimate e = meth.locate(a, m, o);
        ASSERT_EQ(e.status, Status::Ok) << meth.name << " size " << f << (known ? " known" : "") << ": " << e.note;
        EXPECT_LT((e.position - f * p0).norm() / f, 1e-10) << meth.name << " size " << f << (known ? " known" : "");
        EXPECT_NEAR(e.scale, 1.0, 1e-8) << meth.name << " size " << f;
      }
    }
  }
  // Scaled by a power of two, Selig's problem is the same problem in other units: the same
  // digits, scaled.
  const Array a0 = scaled(1.0), a1 = scaled(std::ldexp(1.0, -20));
  const Estimate e0 = findMethod("selig")->locate(a0, test::idealMeasurements(a0, p0, 1.0), Options{});
  const Estimate e1 = findMethod("selig")->locate(a1, test::idealMeasurements(a1, std::ldexp(1.0, -20) * p0, 1.0), Options{});
  ASSERT_EQ(e1.status, Status::Ok) << e1.note;
  EXPECT_EQ(std::ldexp(1.0, 20) * e1.position, e0.position);
  EXPECT_EQ(e1.scale, e0.scale);
  // Readings off the model (one 5 % high): the residual, in m^2, scales with the size squared.
  Measurements m0 = test::idealMeasurements(a0, p0, 1.0), m1 = test::idealMeasurements(a1, std::ldexp(1.0, -20) * p0, 1.0);
  m0.power(1, 1) *= 1.05;
  m1.power(1, 1) *= 1.05;
  const Estimate r0 = findMethod("selig")->locate(a0, m0, Options{}), r1 = findMethod("selig")->locate(a1, m1, Options{});
  ASSERT_EQ(r0.status, Status::Ok) << r0.note;
  EXPECT_GT(r0.residual, 1e-6);
  EXPECT_EQ(std::ldexp(r1.residual, 40), r0.residual);
  EXPECT_EQ(std::ldexp(1.0, 20) * r1.position, r0.position);
}

TEST(Methods, TheEstimatesDoNotDependOnTheNoisesScale) {
  // The weights are relative: sigmas multiplied by 2^j give the same estimates, digit for
  // digit, and ml's residual (normalised by sigma) scaled by 2^-j, at any j the doubles hold.
  // Before, 1 / sigma^2 overflowed at --noise rel=1e-170 or abs=1e-320: spheroid said
  // `insufficient`, ml `failed`, and hanebeck's second solve was silently skipped.
  const Array a = test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}});
  Measurements m = test::idealMeasurements(a, Vec3(0.05, 0.04, 0.03), 1.0);
  for (Eigen::Index e = 0; e < 4; ++e)
    for (Eigen::Index r = 0; r < 4; ++r) m.power(e, r) *= 1 + 1e-3 * std::sin(double(7 * e + 3 * r + 1));
  for (const bool relative : {true, false}) {
    auto noiseAt = [&](int j) {
      NoiseModel nm;
      (relative ? nm.rel : nm.abs) = std::ldexp(relative ? 0.01 : 1e-3, j);
      Options o;
      o.noise = nm;
      return o;
    };
    for (const auto& meth : methods()) {
      const Estimate e0 = meth.locate(a, m, noiseAt(0));
      ASSERT_EQ(e0.status, Status::Ok) << meth.name << ": " << e0.note;
      for (const int j : {-1000, -560, -200, 200, 450, 900}) {
        const double sigmaMax = std::ldexp(relative ? 0.01 * m.power.maxCoeff() : 1e-3, j);
        if (!(sigmaMax < 1e300) || !(std::ldexp(relative ? 0.01 * m.power.minCoeff() : 1e-3, j) > 1e-300)) continue;
        const Estimate e = meth.locate(a, m, noiseAt(j));
        const std::string what = meth.name + (relative ? " rel" : " abs") + " 2^" + std::to_string(j);
        ASSERT_EQ(e.status, Status::Ok) << what << ": " << e.note;
        EXPECT_EQ(e.position, e0.position) << what;
        EXPECT_EQ(e.scale, e0.scale) << what;
        EXPECT_EQ(meth.name == "ml" ? std::ldexp(e.residual, j) : e.residual, e0.residual) << what;
      }
    }
  }
  // Sigmas at the ends of the doubles (subnormal, or 1e-300 against 1e-2 in the two directions
  // of one pair): the weighted pair is the better reading, and every method still locates.
  // (Readings of 1e-18 W, so that ml's normalised residual, ~1e-22 W / sigma, is a double.)
  Measurements faint = m;
  faint.power *= 1e-20;
  for (const auto& meth : methods()) {
    Options o;
    o.noise = NoiseModel{0.0, 1e-22};
    const Estimate e0 = meth.locate(a, faint, o);
    ASSERT_EQ(e0.status, Status::Ok) << meth.name << ": " << e0.note;
    for (const double abs : {1e-320, 1e300}) {
      o.noise = NoiseModel{0.0, abs};
      const Estimate e = meth.locate(a, faint, o);
      ASSERT_EQ(e.status, Status::Ok) << meth.name << " abs " << abs << ": " << e.note;
      EXPECT_LT((e.position - e0.position).norm(), 1e-9) << meth.name << " abs " << abs;
    }
  }
  m.stderr_.setConstant(1e-2);
  m.stderr_(0, 1) = 1e-300;
  const PairW w = PairW::of(m, std::nullopt);
  EXPECT_EQ(w.combined(0, 1), 1 / std::sqrt(m.power(0, 1)));
  EXPECT_EQ(w.combined(1, 0), w.combined(0, 1));
  ASSERT_TRUE(w.combined.allFinite());
}

TEST(Methods, TheSolutionIsOnTheSideTheSensorsFace) {
  // The readings of a point and of its mirror image in the array's plane are the same; the
  // sensors' side (Array::facing) picks it. A board on a ceiling faces down, one in a laptop's
  // lid faces sideways: before, every method put the object behind them, on the +z side.
  const std::vector<Vec3> flat = {{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}};
  struct Case {
    Eigen::Matrix3d turn;  // applied to the flat layout, its +z axis and the point above it
    const char* what;
  };
  const Case cases[] = {{Eigen::Matrix3d::Identity(), "facing up"},
                        {Eigen::AngleAxisd(kPi, Vec3::UnitX()).toRotationMatrix(), "on a ceiling"},
                        {Eigen::AngleAxisd(kPi / 2, Vec3::UnitX()).toRotationMatrix(), "on a wall, facing -y"},
                        {Eigen::AngleAxisd(-kPi / 2, Vec3::UnitY()).toRotationMatrix(), "on a wall, facing -x"},
                        {Eigen::AngleAxisd(2.5, Vec3(1, 2, 3).normalized()).toRotationMatrix(), "tilted"}};
  for (const Case& c : cases) {
    std::vector<Vec3> pts;
    for (const Vec3& q : flat) pts.push_back(c.turn * q);
    Array a = test::colocated(pts);
    a.facing = c.turn * Vec3(0.0, 0.0, 2.0);  // any length
    const Vec3 p = c.turn * Vec3(0.05, 0.04, 0.03);
    const Measurements m = test::idealMeasurements(a, p, 1.0);
    for (const auto& meth : methods()) {
      const Estimate e = meth.locate(a, m, Options{});
      ASSERT_EQ(e.status, Status::Ok) << meth.name << " " << c.what << ": " << e.note;
      EXPECT_LT((e.position - p).norm(), 1e-9) << meth.name << " " << c.what << ": " << toString(e.position) << " for " << toString(p);
    }
  }
  // An array that does not say which side it faces: the +z side (000's convention).
  const Array down = test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}});
  const Estimate e = findMethod("ml")->locate(down, test::idealMeasurements(down, Vec3(0.05, 0.04, -0.03), 1.0), Options{});
  ASSERT_EQ(e.status, Status::Ok) << e.note;
  EXPECT_LT((e.position - Vec3(0.05, 0.04, 0.03)).norm(), 1e-9) << toString(e.position);
}

TEST(Methods, DenormalKnownGainIsNotOk) {
  // fuzz_localizers (tests/fuzz/corpus/localizers/crash-ok-nonfinite.bin): a known gain of
  // 8e-320 made hanebeck's ranges overflow, and it returned `ok` with a NaN position.
  const Array a = test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}});
  Options o;
  o.gain = 8.13281e-320;
  for (const auto& meth : methods()) {
    const Estimate e = meth.run(a, test::idealMeasurements(a, Vec3(0.05, 0.04, 0.03), 1.0), o);
    if (e.status == Status::Ok) {
      EXPECT_TRUE(e.position.allFinite()) << meth.name;
    }
  }
}

TEST(ArrayGeometry, FrameAndDiameterFollowTheArrayTheyAreAskedFor) {
  // The plane frame and the diameter are remembered per thread for the last array: asking
  // for another array, or for the same one moved, gives that array's values.
  const Array flat = test::colocated({{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}});
  const Array tilted = test::colocated({{0, 0, 0}, {0.2, 0, 0.2}, {0, 0.1, 0}});
  for (int pass = 0; pass < 2; ++pass) {
    EXPECT_NEAR(flat.diameter(), std::sqrt(0.02), 1e-15);
    EXPECT_NEAR(PlaneFrame::of(flat).R.row(2).dot(Vec3::UnitZ()), 1.0, 1e-12);
    EXPECT_NEAR(tilted.diameter(), std::sqrt(0.2 * 0.2 + 0.1 * 0.1 + 0.2 * 0.2), 1e-15);
    EXPECT_NEAR(std::abs(PlaneFrame::of(tilted).R.row(2).dot(Vec3(-1, 0, 1).normalized())), 1.0, 1e-12);
  }
  Array moved = flat;
  moved.emitters[1].x() = moved.receivers[1].x() = 0.3;
  EXPECT_NEAR(moved.diameter(), std::sqrt(0.09 + 0.01), 1e-15);
  EXPECT_NEAR(PlaneFrame::of(moved).origin.x(), (0.3) / 3, 1e-15);
}

// A known gain is the scale every method reports, as given: exactly, at any magnitude of the
// readings (selig carried it through its unit scaling, 1e-320 came back as 1.034e-320), and
// the positions are the gain-1 ones to 1e-9 of the array.
TEST(Methods, AKnownGainIsReportedAsGiven) {
  const Array a = test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}});
  const Vec3 p(0.05, 0.04, 0.03);
  for (const double g : {1e-290, 3.7, 1e290}) {
    const Measurements m = test::idealMeasurements(a, p, g);
    Options o;
    o.gain = g;
    for (const auto& meth : methods()) {
      const Estimate e = meth.locate(a, m, o);
      ASSERT_EQ(e.status, Status::Ok) << meth.name << " g " << g << ": " << e.note;
      EXPECT_EQ(e.scale, g) << meth.name;
      EXPECT_LT((e.position - p).norm(), 1e-9) << meth.name << " g " << g;
    }
  }
}
