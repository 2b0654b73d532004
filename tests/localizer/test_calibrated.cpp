// The calibrated forward model: interpolation, fitting, the file format and
// maximum likelihood against it, on data whose answer is known.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "common.h"
#include "glint/localizer/calibrated.h"
#include "glint/localizer/crlb.h"

#include <Eigen/LU>
#include "glint/optics/error.h"
#include "glint/optics/special.h"

using namespace glint;
using namespace glint::localizer;

namespace {

Array layoutM() {
  // 000's worked example in metres.
  return test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}});
}
std::vector<Vec3> up(std::size_t n) { return std::vector<Vec3>(n, Vec3::UnitZ()); }

struct Grid {
  Vec3 lo, hi;
  std::array<int, 3> steps;
  std::vector<Vec3> nodes() const {
    std::vector<Vec3> v;
    for (int k = 0; k < steps[2]; ++k)
      for (int j = 0; j < steps[1]; ++j)
        for (int i = 0; i < steps[0]; ++i) {
          const int id[3] = {i, j, k};
          Vec3 p;
          for (int a = 0; a < 3; ++a) p[a] = steps[std::size_t(a)] == 1 ? lo[a] : lo[a] + (hi[a] - lo[a]) * id[a] / (steps[std::size_t(a)] - 1);
          v.push_back(p);
        }
    return v;
  }
};

// A parametric law over 000's layout (a: layoutM()) with exponents and constants of its own.
CalibratedModel parametricLaw(const Array& a) {
  CalibratedModel law;
  law.form = CalibratedModel::Form::Parametric;
  law.names = a.names, law.emitters = a.emitters, law.receivers = a.receivers, law.normals = up(4);
  law.lo = Vec3(0.03, 0.03, 0.02), law.hi = Vec3(0.08, 0.09, 0.06);
  law.aE = 1.3, law.aR = 0.7, law.kSum = 1.1, law.kProd = 1.4, law.bPhase = 0.6;
  law.constant.resize(16);
  for (std::size_t k = 0; k < 16; ++k) law.constant[k] = -10.0 + 0.1 * double(k);
  return law;
}

CalibrationData sample(const Array& a, const std::vector<Vec3>& ps, const std::function<double(std::size_t, std::size_t, const Vec3&)>& power) {
  const std::size_t n = a.size();
  CalibrationData d;
  d.positions = ps;
  d.power.resize(Eigen::Index(ps.size()), Eigen::Index(n * n));
  d.stderr_ = Eigen::MatrixXd::Zero(Eigen::Index(ps.size()), Eigen::Index(n * n));
  for (std::size_t i = 0; i < ps.size(); ++i)
    for (std::size_t k = 0; k < n * n; ++k) d.power(Eigen::Index(i), Eigen::Index(k)) = power(k / n, k % n, ps[i]);
  return d;
}

// A field outside the parametric family (eq. 1 with a 30 % ripple over 8 cm), and the 1 cm
// grid over 000's working volume it is tabulated on.
std::function<double(std::size_t, std::size_t, const Vec3&)> rippleField(const Array& a) {
  return [a](std::size_t e, std::size_t r, const Vec3& p) {
    return optics::idealPower(ForwardModel::Sum, p, a.emitters[e], a.receivers[r], 1.0) *
           (1.0 + 0.3 * std::sin(2 * M_PI * p.x() / 0.08 + double(e)) * std::cos(2 * M_PI * p.y() / 0.10 + double(r)));
  };
}
Grid rippleGrid() { return Grid{{0.03, 0.03, 0.02}, {0.08, 0.09, 0.06}, {6, 7, 5}}; }

}  // namespace

TEST(Calibrated, TableReproducesNodesAndInterpolatesSmoothlyWithTheRightGradient) {
  const Array a = layoutM();
  const Grid g{{0.03, 0.03, 0.02}, {0.08, 0.09, 0.06}, {6, 7, 5}};
  optics::Rng rng(test::testSeed(), 1, 0, 0);
  // eq. 1 is inside the parametric family: the table's residual is zero and the model exact.
  auto ideal = [&a](std::size_t e, std::size_t r, const Vec3& p) { return optics::idealPower(ForwardModel::Sum, p, a.emitters[e], a.receivers[r], 1.0); };
  const CalibratedModel c = fitCalibratedTable(a, up(4), sample(a, g.nodes(), ideal), g.lo, g.hi, g.steps);
  EXPECT_NEAR(c.kSum + 2 * c.kProd, 2.0, 1e-6);  // (log s and log(de dr) are nearly collinear for co-located sensors)
  // A field outside the family (a ripple of 30 % over 8 cm): nodes exact, gradient = finite
  // differences of the interpolant, and the 1 cm grid's interpolation error small.
  auto ripple = [&](std::size_t e, std::size_t r, const Vec3& p) {
    return ideal(e, r, p) * (1.0 + 0.3 * std::sin(2 * M_PI * p.x() / 0.08 + double(e)) * std::cos(2 * M_PI * p.y() / 0.10 + double(r)));
  };
  const CalibratedModel w = fitCalibratedTable(a, up(4), sample(a, g.nodes(), ripple), g.lo, g.hi, g.steps);
  for (const Vec3& p : g.nodes()) EXPECT_NEAR(w.logPower(5, p), std::log(ripple(1, 1, p)), 1e-12);
  double worstIdeal = 0, worstRipple = 0;
  for (int t = 0; t < 200; ++t) {
    const Vec3 p = g.lo + Vec3(rng.uniform(), rng.uniform(), rng.uniform()).cwiseProduct(g.hi - g.lo);
    const std::size_t k = std::size_t(t % 16);
    worstIdeal = std::max(worstIdeal, std::abs(c.logPower(k, p) - std::log(ideal(k / 4, k % 4, p))));
    worstRipple = std::max(worstRipple, std::abs(w.logPower(k, p) - std::log(ripple(k / 4, k % 4, p))));
    Vec3 grad;
    w.logPower(k, p, &grad);
    for (int ax = 0; ax < 3; ++ax) {
      const double h = 1e-7;
      Vec3 d = Vec3::Zero();
      d[ax] = h;
      const double fd = (w.logPower(k, p + d) - w.logPower(k, p - d)) / (2 * h);
      EXPECT_NEAR(grad[ax], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "axis " << ax;
    }
  }
  std::cout << "worst |ln P error|: eq. 1 " << worstIdeal << ", rippled field " << worstRipple << "\n";
  EXPECT_LT(worstIdeal, 1e-9);
  EXPECT_LT(worstRipple, 0.03);
}

TEST(Calibrated, TableLocalisesOffNodePositions) {
  // Calibrated on the ideal model with a 5 mm grid, ML against the table finds off-node
  // positions of ideal data to the interpolation error (gain unknown and different).
  const Array a = layoutM();
  const Grid g{{0.03, 0.03, 0.02}, {0.08, 0.09, 0.06}, {11, 13, 9}};
  auto ideal = [&a](std::size_t e, std::size_t r, const Vec3& p) { return optics::idealPower(ForwardModel::Sum, p, a.emitters[e], a.receivers[r], 1.0); };
  const CalibratedModel c = fitCalibratedTable(a, up(4), sample(a, g.nodes(), ideal), g.lo, g.hi, g.steps);
  optics::Rng rng(test::testSeed(), 2, 0, 0);
  double worst = 0;
  for (int t = 0; t < 40; ++t) {
    const Vec3 p = g.lo + Vec3(0.1 + 0.8 * rng.uniform(), 0.1 + 0.8 * rng.uniform(), 0.1 + 0.8 * rng.uniform()).cwiseProduct(g.hi - g.lo);
    const Measurements m = test::idealMeasurements(a, p, 3.7);
    const Estimate e = locateCalibrated(c, a, m, Options{});
    ASSERT_EQ(e.status, Status::Ok) << e.note;
    worst = std::max(worst, (e.position - p).norm());
    EXPECT_NEAR(e.scale, 3.7, 3.7 * 1e-2);
  }
  std::cout << "table (5 mm grid) on ideal data: worst error " << worst * 1e3 << " mm\n";
  EXPECT_LT(worst, 5e-5);
}

TEST(Calibrated, ParametricFitRecoversItsOwnLawAndLocalisesExactly) {
  const Array a = layoutM();
  const CalibratedModel truth = parametricLaw(a);
  const Grid g{truth.lo, truth.hi, {4, 4, 3}};
  const CalibratedModel m = fitCalibratedParametric(
      a, up(4), sample(a, g.nodes(), [&](std::size_t e, std::size_t r, const Vec3& p) { return std::exp(truth.logPower(e * 4 + r, p)); }));
  EXPECT_NEAR(m.aE, 1.3, 1e-7);
  EXPECT_NEAR(m.aR, 0.7, 1e-7);
  EXPECT_NEAR(m.kSum, 1.1, 1e-7);
  EXPECT_NEAR(m.kProd, 1.4, 1e-7);
  EXPECT_NEAR(m.bPhase, 0.6, 1e-7);
  // ML against the fitted law on readings of the true law: the truth, to rounding.
  const Vec3 p(0.052, 0.061, 0.037);
  Measurements meas(4);
  for (std::size_t k = 0; k < 16; ++k) meas.power(Eigen::Index(k / 4), Eigen::Index(k % 4)) = 2.0 * std::exp(truth.logPower(k, p));
  const Estimate e = locateCalibrated(m, a, meas, Options{});
  ASSERT_EQ(e.status, Status::Ok) << e.note;
  EXPECT_LT((e.position - p).norm(), 1e-8);
  EXPECT_NEAR(e.scale, 2.0, 1e-6);
  // Known gain: the same answer.
  Options known;
  known.gain = 2.0;
  EXPECT_LT((locateCalibrated(m, a, meas, known).position - p).norm(), 1e-8);
}

TEST(Calibrated, GoodnessOfFitIsUniformOnReadingsOfTheModel) {
  // Readings of a parametric law with Gaussian noise of the standard errors they carry,
  // localised against that law: ln P has sigma = stderr / P to first order, the minimised cost
  // is chi^2 with 16 - 4 degrees of freedom and fitP is uniform. Without standard errors: NaN.
  const Array a = layoutM();
  const CalibratedModel law = parametricLaw(a);
  const Vec3 p(0.052, 0.061, 0.037);
  optics::Rng rng(test::testSeed(), 311, 0);
  const double rel = 1e-3;
  const int trials = 1000;
  int below[3] = {0, 0, 0};
  Measurements m(4);
  for (int t = 0; t < trials; ++t) {
    for (std::size_t k = 0; k < 16; ++k) {
      const double P = 2.0 * std::exp(law.logPower(k, p));
      const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
      const double xi = std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
      m.power(Eigen::Index(k / 4), Eigen::Index(k % 4)) = P * (1 + rel * xi);
      m.stderr_(Eigen::Index(k / 4), Eigen::Index(k % 4)) = rel * P;
    }
    const Estimate e = locateCalibrated(law, a, m, Options{});
    ASSERT_EQ(e.status, Status::Ok) << e.note;
    ASSERT_TRUE(std::isfinite(e.fitP));
    below[0] += e.fitP < 0.05, below[1] += e.fitP < 0.5, below[2] += e.fitP < 0.95;
  }
  const double q[3] = {0.05, 0.5, 0.95};
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(double(below[k]) / trials, q[k], 4 * std::sqrt(q[k] * (1 - q[k]) / trials)) << "P(fitP < " << q[k] << ")";
  m.stderr_.setZero();
  EXPECT_TRUE(std::isnan(locateCalibrated(law, a, m, Options{}).fitP));
}

// The held-out positions: inside the box, on no node plane of any grid, and spread over it.
TEST(Calibrated, HeldOutPositionsFillTheBoxOffTheNodePlanes) {
  const Vec3 lo(0.03, 0.03, 0.02), hi(0.08, 0.09, 0.06);
  const auto ps = heldOutPositions(lo, hi, 64);
  ASSERT_EQ(ps.size(), 64u);
  int octant[8] = {};
  for (const Vec3& p : ps) {
    for (int ax = 0; ax < 3; ++ax) {
      const double u = (p[ax] - lo[ax]) / (hi[ax] - lo[ax]);
      EXPECT_GT(u, 0.0);
      EXPECT_LT(u, 1.0);
      for (int steps = 2; steps <= 12; ++steps) {  // node planes of grids of 2..12 steps
        const double t = u * (steps - 1);
        EXPECT_GT(std::abs(t - std::round(t)), 1e-4) << "axis " << ax << ", " << steps << " steps";
      }
    }
    ++octant[((p.x() - lo.x()) > 0.5 * (hi.x() - lo.x())) + 2 * ((p.y() - lo.y()) > 0.5 * (hi.y() - lo.y())) +
             4 * ((p.z() - lo.z()) > 0.5 * (hi.z() - lo.z()))];
  }
  for (int o = 0; o < 8; ++o) EXPECT_GE(octant[o], 4) << "octant " << o;  // 8 expected in each
  const auto flat = heldOutPositions(lo, Vec3(0.08, 0.09, 0.02), 5);
  for (const Vec3& p : flat) EXPECT_EQ(p.z(), 0.02);
}

// modelError from held-out readings is the table's interpolation error: against the RMS of
// the true ln-error over 20000 random points of the box (a field outside the parametric
// family, so the table has something to interpolate), noise-free and with noise whose
// stderr the readings carry; the calibration's own relError is taken out in quadrature.
TEST(Calibrated, HeldOutModelErrorIsTheTablesInterpolationError) {
  const Array a = layoutM();
  const Grid g = rippleGrid();
  const auto ripple = rippleField(a);
  CalibratedModel w = fitCalibratedTable(a, up(4), sample(a, g.nodes(), ripple), g.lo, g.hi, g.steps);
  optics::Rng rng(test::testSeed(), 17, 0, 0);
  std::vector<double> truth(16, 0.0);
  const int dense = 20000;
  for (int t = 0; t < dense; ++t) {
    const Vec3 p = g.lo + Vec3(rng.uniform(), rng.uniform(), rng.uniform()).cwiseProduct(g.hi - g.lo);
    for (std::size_t k = 0; k < 16; ++k) truth[k] += std::pow(w.logPower(k, p) - std::log(ripple(k / 4, k % 4, p)), 2) / dense;
  }
  const auto ho = heldOutPositions(g.lo, g.hi, 64);
  CalibrationData clean = sample(a, ho, ripple);
  w.relError.assign(16, 0.0);
  setModelError(w, clean);
  CalibrationData noisy = clean;
  const double rel = 0.004;  // about the interpolation error
  for (Eigen::Index i = 0; i < noisy.power.rows(); ++i)
    for (Eigen::Index k = 0; k < 16; ++k) {
      const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
      noisy.power(i, k) *= std::exp(rel * std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2));
      noisy.stderr_(i, k) = rel * noisy.power(i, k);
    }
  CalibratedModel wn = w;
  setModelError(wn, noisy);
  double worst = 0;
  for (std::size_t k = 0; k < 16; ++k) {
    const double t = std::sqrt(truth[k]);
    ASSERT_GT(t, 1e-3) << k;
    EXPECT_NEAR(w.modelError[k], t, 0.2 * t) << "pair " << k;
    EXPECT_NEAR(wn.modelError[k], t, 0.45 * t) << "pair " << k << " (noisy)";
    worst = std::max(worst, std::abs(w.modelError[k] / t - 1));
  }
  std::cout << "held-out model error vs the dense truth: worst relative difference " << worst << "\n";
  CalibratedModel wc = w;
  wc.relError.assign(16, 0.002);
  setModelError(wc, clean);
  for (std::size_t k = 0; k < 16; ++k)
    EXPECT_NEAR(wc.modelError[k] * wc.modelError[k], w.modelError[k] * w.modelError[k] - 0.002 * 0.002, 1e-15) << k;
  // The parametric form's in-sample error: 0 on its own law, the ripple's size off it.
  const CalibratedModel law = parametricLaw(a);
  auto ofLaw = [&](std::size_t e, std::size_t r, const Vec3& p) { return std::exp(law.logPower(e * 4 + r, p)); };
  const CalibrationData exact = sample(a, g.nodes(), ofLaw);
  CalibratedModel pm = fitCalibratedParametric(a, up(4), exact);
  setModelError(pm, exact, true, 16 + 5);
  for (std::size_t k = 0; k < 16; ++k) EXPECT_LT(pm.modelError[k], 1e-7) << k;
  const CalibrationData off = sample(a, g.nodes(), ripple);
  CalibratedModel po = fitCalibratedParametric(a, up(4), off);
  setModelError(po, off, true, 16 + 5);
  for (std::size_t k = 0; k < 16; ++k) EXPECT_GT(po.modelError[k], 0.01) << k;
}

// The goodness of fit tests the residuals against the model's error too; the estimate, whose
// weights leave it out, is the same.
TEST(Calibrated, GoodnessOfFitCountsTheModelsOwnError) {
  const Array a = layoutM();
  const Grid g = rippleGrid();
  const auto ripple = rippleField(a);
  CalibratedModel w = fitCalibratedTable(a, up(4), sample(a, g.nodes(), ripple), g.lo, g.hi, g.steps);
  w.relError.assign(16, 1e-4);
  CalibratedModel wm = w;
  setModelError(wm, sample(a, heldOutPositions(g.lo, g.hi, 64), ripple));
  const Vec3 p(0.0537, 0.0462, 0.0391);  // inside a cell
  Measurements m(4);
  const double rel = 1e-4;
  for (std::size_t k = 0; k < 16; ++k) {
    m.power(Eigen::Index(k / 4), Eigen::Index(k % 4)) = ripple(k / 4, k % 4, p);
    m.stderr_(Eigen::Index(k / 4), Eigen::Index(k % 4)) = rel * ripple(k / 4, k % 4, p);
  }
  const Estimate e0 = locateCalibrated(w, a, m, Options{}), e1 = locateCalibrated(wm, a, m, Options{});
  ASSERT_EQ(e0.status, Status::Ok) << e0.note;
  ASSERT_EQ(e1.status, Status::Ok) << e1.note;
  EXPECT_EQ(e0.position, e1.position);
  EXPECT_EQ(e0.scale, e1.scale);
  double chi2 = 0, chi2Noise = 0;
  for (std::size_t k = 0; k < 16; ++k) {
    const double d = std::log(ripple(k / 4, k % 4, p)) - std::log(e1.scale) - wm.logPower(k, e1.position);
    chi2 += d * d / (rel * rel + 1e-8 + wm.modelError[k] * wm.modelError[k]);
    chi2Noise += d * d / (rel * rel + 1e-8);
  }
  EXPECT_NEAR(e1.fitP, optics::chiSquareSurvival(chi2, 12), 1e-9);
  EXPECT_NEAR(e0.fitP, optics::chiSquareSurvival(chi2Noise, 12), 1e-9);
  std::cout << "fitP of noise-free readings off the nodes: " << e0.fitP << " without the model error, " << e1.fitP << " with it\n";
  EXPECT_LT(e0.fitP, 1e-3);  // the interpolation error alone fails the test...
  EXPECT_GT(e1.fitP, 0.01);  // ...and is what the model error accounts for
}

TEST(Calibrated, FileRoundTripAndBadFiles) {
  namespace fs = std::filesystem;
  const Array a = layoutM();
  const Grid g{{0.03, 0.03, 0.02}, {0.08, 0.09, 0.06}, {3, 3, 3}};
  auto ideal = [&a](std::size_t e, std::size_t r, const Vec3& p) {
    if (e == 0 && r == 3) return 0.0;                        // F1 -> F4 never sees light
    if (e == 1 && r == 2 && p.z() < 0.03) return 0.0;        // F2 -> F3 is dark on the lowest layer
    return optics::idealPower(ForwardModel::Sum, p, a.emitters[e], a.receivers[r], 1.0);
  };
  const CalibratedModel c = fitCalibratedTable(a, up(4), sample(a, g.nodes(), ideal), g.lo, g.hi, g.steps);
  EXPECT_FALSE(c.usable(3));
  // Dark at a third of the nodes: usable, with the floor (a tenth of its smallest power) there.
  ASSERT_TRUE(c.usable(6));
  double minPositive = 1e300;
  for (const Vec3& q : g.nodes())
    if (q.z() >= 0.03) minPositive = std::min(minPositive, ideal(1, 2, q));
  EXPECT_NEAR(c.logPower(6, g.lo), std::log(0.1 * minPositive), 1e-9);
  EXPECT_NEAR(c.logPower(6, g.hi), std::log(ideal(1, 2, g.hi)), 1e-9);
  const fs::path dir = fs::temp_directory_path() / ("glint_cal_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "m.json").string();
  std::ofstream(path, std::ios::binary) << calibratedModelJson(c);
  const CalibratedModel l = loadCalibratedModel(path);
  EXPECT_EQ(l.names, c.names);
  EXPECT_FALSE(l.usable(3));
  const Vec3 p(0.051, 0.047, 0.033);
  for (std::size_t k : {0u, 5u, 15u}) EXPECT_EQ(l.logPower(k, p), c.logPower(k, p)) << "bit-identical after the round trip";
  {  // the calibration's scene, table by table, round trips (and is an object of texts)
    CalibratedModel r = c;
    r.sceneTables = {{"object", "ab12"}, {"material", "cd34"}};
    std::ofstream(path, std::ios::binary) << calibratedModelJson(r);
    EXPECT_EQ(loadCalibratedModel(path).sceneTables, r.sceneTables);
    EXPECT_TRUE(l.sceneTables.empty()) << "no record: none read";
    std::string t = calibratedModelJson(r);
    t.replace(t.find("\"ab12\""), 6, "12");
    std::ofstream(path, std::ios::binary) << t;
    try {
      loadCalibratedModel(path);
      ADD_FAILURE() << "no error for a number in scene_tables_sha256";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("scene_tables_sha256.object must be a sha256 text"), std::string::npos) << e.what();
    }
  }
  const std::string text = calibratedModelJson(c);
  auto bad = [&](const std::string& from, const std::string& to, const std::string& want) {
    std::string t = text;
    const auto at = t.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    const std::string bp = (dir / "bad.json").string();
    std::ofstream(bp) << t;
    try {
      loadCalibratedModel(bp);
      ADD_FAILURE() << "no error for " << want;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    }
  };
  bad("\"glint-calibrated-model\"", "\"other\"", "format");
  bad("\"form\": \"table\"", "\"form\": \"spline\"", "form");
  bad("\"steps\"", "\"stepz\"", "steps is required");
  bad("\"receiver\": \"S1\"", "\"receiver\": \"S9\"", "pairs[1]");
  bad("\"box_max_m\": [", "\"box_max_m\": [-1,", "box_max_m");
  bad("\"rel_model_error\": 0", "\"rel_model_error\": -1", "pairs[0].rel_model_error must be >= 0");
  try {
    loadCalibratedModel((dir / "none.json").string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
  fs::remove_all(dir);
}

// Identifiability (identifiability.h): three co-located sensors with an unknown gain are a
// symmetry of the ideal model the table corrects: unidentifiable, whatever the fit; with the
// gain known the same model localises. A model whose readings do not depend on p at all is
// caught by its own Jacobian.
TEST(Calibrated, UnidentifiableLayoutsAndModelsAreNeverOk) {
  const Array a = test::colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}});
  CalibratedModel m;
  m.form = CalibratedModel::Form::Parametric;
  m.names = a.names, m.emitters = a.emitters, m.receivers = a.receivers, m.normals = up(3);
  m.lo = Vec3(0.03, 0.03, 0.02), m.hi = Vec3(0.08, 0.09, 0.06);
  m.aE = 1, m.aR = 1, m.kSum = 0.78, m.kProd = 1.72, m.bPhase = 0.63;
  m.constant.assign(9, -10.0);
  const Vec3 p(0.05, 0.04, 0.03);
  Measurements meas(3);
  for (std::size_t k = 0; k < 9; ++k) meas.power(Eigen::Index(k / 3), Eigen::Index(k % 3)) = 2.0 * std::exp(m.logPower(k, p));
  const Estimate e = locateCalibrated(m, a, meas, Options{});
  EXPECT_EQ(e.status, Status::Unidentifiable);
  EXPECT_NE(e.note.find("3 co-located sensors"), std::string::npos) << e.note;
  Options known;
  known.gain = 2.0;
  const Estimate k = locateCalibrated(m, a, meas, known);
  ASSERT_EQ(k.status, Status::Ok) << k.note;
  EXPECT_LT((k.position - p).norm(), 1e-8);

  const Array four = layoutM();
  CalibratedModel flat;
  flat.form = CalibratedModel::Form::Parametric;
  flat.names = four.names, flat.emitters = four.emitters, flat.receivers = four.receivers, flat.normals = up(4);
  flat.lo = m.lo, flat.hi = m.hi;
  flat.aE = flat.aR = flat.kSum = flat.kProd = flat.bPhase = 0;  // ln P = c_er everywhere
  flat.constant.assign(16, -10.0);
  Measurements same(4);
  same.power.setConstant(std::exp(-10.0));
  const Estimate f = locateCalibrated(flat, four, same, Options{});
  EXPECT_EQ(f.status, Status::Unidentifiable) << statusName(f.status) << " " << f.note;
}

// The model does not extrapolate: readings from outside the calibrated box give an ok estimate
// held on the face it was left through, which onFace marks; estimates inside are not marked.
TEST(Calibrated, EstimatesOfPositionsOutsideTheBoxAreHeldOnItsFaces) {
  const Array a = layoutM();
  const Grid g{{0.03, 0.03, 0.02}, {0.08, 0.09, 0.06}, {6, 7, 5}};
  auto ideal = [&a](std::size_t e, std::size_t r, const Vec3& p) { return optics::idealPower(ForwardModel::Sum, p, a.emitters[e], a.receivers[r], 1.0); };
  const CalibratedModel c = fitCalibratedTable(a, up(4), sample(a, g.nodes(), ideal), g.lo, g.hi, g.steps);
  // onFace: the six faces within 1e-9 of the diagonal, not the inside, not a flat axis.
  const double diag = (g.hi - g.lo).norm();
  EXPECT_TRUE(c.onFace(Vec3(0.05, 0.05, 0.06)));
  EXPECT_TRUE(c.onFace(Vec3(0.03 + 0.5e-9 * diag, 0.05, 0.04)));
  EXPECT_FALSE(c.onFace(Vec3(0.03 + 2e-9 * diag, 0.05, 0.04)));
  EXPECT_FALSE(c.onFace(Vec3(0.05, 0.05, 0.04)));
  CalibratedModel slab = c;
  slab.hi.z() = slab.lo.z();  // a calibration at one height: z is no face
  EXPECT_FALSE(slab.onFace(Vec3(0.05, 0.05, 0.02)));
  EXPECT_TRUE(slab.onFace(Vec3(0.08, 0.05, 0.02)));
  struct Case {
    Vec3 truth;
    int axis;      // the coordinate held on a face (-1: none)
    double value;  // there
  };
  for (const Case& k : {Case{{0.05, 0.05, 0.04}, -1, 0}, Case{{0.05, 0.05, 0.09}, 2, 0.06}, Case{{0.01, 0.05, 0.04}, 0, 0.03},
                        Case{{0.05, 0.12, 0.04}, 1, 0.09}}) {
    const Estimate e = locateCalibrated(c, a, test::idealMeasurements(a, k.truth, 2.0), Options{});
    ASSERT_EQ(e.status, Status::Ok) << e.note;
    EXPECT_EQ(c.onFace(e.position), k.axis >= 0) << e.position.transpose();
    if (k.axis >= 0) EXPECT_NEAR(e.position[k.axis], k.value, 1e-9 * diag) << e.position.transpose();
    else EXPECT_LT((e.position - k.truth).norm(), 1e-4);
  }
}

// The bound against a calibrated model is the Fisher bound of its powers. Reference 1: a
// parametric law that is eq. 1 (c = ln g, aE = aR = kProd = bPhase = 0, kSum = 2) gives
// cramerRao's bound for the sum model at gain g, through two separate gradient codes.
// Reference 2: on a rippled table, the Fisher matrix written out here from central
// differences of ln P and a per-receiver reading law, inverted by LU.
TEST(Calibrated, CramerRaoBoundIsTheFisherBoundOfTheModelsPowers) {
  const Array a = layoutM();
  const Vec3 p(0.0537, 0.0462, 0.0391);  // inside a cell
  // A reading law that differs per receiver (shot-like in P plus a floor): sigma(r, P).
  const SigmaOfReading sigma = [](std::size_t r, double P) { return std::sqrt(1e-4 * (1.0 + double(r)) * P * 1e-9 + 1e-26); };
  CalibratedModel eq1;
  eq1.form = CalibratedModel::Form::Parametric;
  eq1.names = a.names, eq1.emitters = a.emitters, eq1.receivers = a.receivers, eq1.normals = up(4);
  eq1.lo = Vec3(0.03, 0.03, 0.02), eq1.hi = Vec3(0.08, 0.09, 0.06);
  eq1.aE = eq1.aR = eq1.kProd = eq1.bPhase = 0, eq1.kSum = 2;
  const double g = 3e-11;
  eq1.constant.assign(16, std::log(g));
  for (const bool unknown : {true, false}) {
    const Crlb want = cramerRao(a, p, ForwardModel::Sum, g, sigma, unknown);
    const Crlb got = cramerRaoCalibrated(eq1, a, p, sigma, unknown);
    ASSERT_TRUE(want.ok && got.ok) << want.note << " / " << got.note;
    EXPECT_LT((got.cov - want.cov).norm(), 1e-9 * want.cov.norm()) << unknown;
    EXPECT_NEAR(got.sqrtTrace, want.sqrtTrace, 1e-9 * want.sqrtTrace);
    EXPECT_NEAR(got.gdop, want.gdop, 1e-12 * want.gdop);
  }

  const Grid gr = rippleGrid();
  const auto ripple = rippleField(a);
  const CalibratedModel table = fitCalibratedTable(a, up(4), sample(a, gr.nodes(), ripple), gr.lo, gr.hi, gr.steps);
  Eigen::MatrixXd J(16, 4);  // rows: dP / d(p, ln g) / sigma
  for (std::size_t k = 0; k < 16; ++k) {
    const double P = std::exp(table.logPower(k, p)), s = sigma(k % 4, P), h = 1e-6;
    for (int c = 0; c < 3; ++c) {
      Vec3 up_ = p, dn = p;
      up_[c] += h, dn[c] -= h;
      J(Eigen::Index(k), c) = (std::exp(table.logPower(k, up_)) - std::exp(table.logPower(k, dn))) / (2 * h) / s;
    }
    J(Eigen::Index(k), 3) = P / s;
  }
  for (const bool unknown : {true, false}) {
    const Eigen::MatrixXd Ju = unknown ? J : Eigen::MatrixXd(J.leftCols(3));
    const Eigen::Matrix3d want = Eigen::FullPivLU<Eigen::MatrixXd>(Ju.transpose() * Ju).inverse().topLeftCorner<3, 3>();
    const Crlb got = cramerRaoCalibrated(table, a, p, sigma, unknown);
    ASSERT_TRUE(got.ok) << got.note;
    EXPECT_LT((got.cov - want).norm(), 1e-5 * want.norm()) << unknown << "\n" << got.cov << "\n" << want;
  }

  const Crlb out = cramerRaoCalibrated(table, a, Vec3(0.0537, 0.0462, 0.07), sigma, true);
  EXPECT_FALSE(out.ok);
  EXPECT_NEAR(out.gdop, cramerRao(a, Vec3(0.0537, 0.0462, 0.07), ForwardModel::Sum, 1.0, NoiseModel{0.01, 0}, true).gdop, 1e-12)
      << "GDOP is the geometry's, model or no model";
  EXPECT_NE(out.note.find("outside the calibrated box"), std::string::npos) << out.note;
  EXPECT_TRUE(cramerRaoCalibrated(table, a, table.hi, sigma, true).ok) << "the box's corner is inside it";
}
