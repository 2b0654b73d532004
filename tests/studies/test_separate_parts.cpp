// Emitters and receivers as separate parts ([[emitters]], [[receivers]], pairs; docs/scene-format.md):
// the parser, the ideal readings against ml and hanebeck (exact foci), ray-traced powers against
// the co-located scenes of the same geometry, and the CRLB against a finite-difference Fisher
// matrix written here from 000 eq. 1.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <unistd.h>

#include "glint/localizer/calibrated.h"
#include "glint/localizer/crlb.h"
#include "glint/localizer/identifiability.h"
#include "glint/localizer/registry.h"
#include "glint/optics/error.h"
#include "glint/scenes/scene_parser.h"
#include "glint/studies/array.h"
#include "glint/studies/calibrate.h"
#include "glint/studies/simulate.h"

using namespace glint;

namespace {

std::string src(const std::string& rel) { return std::string(GLINT_SOURCE_DIR) + "/" + rel; }

std::string errorOf(const std::string& toml) {
  try {
    scenes::parseSceneString(toml, "parts.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// The readings of 000 eq. 1, g / (|p - e| + |p - r|)^2, written out here, for the measured pairs.
localizer::Measurements idealReadings(const localizer::Array& a, const Vec3& p, double g) {
  localizer::Measurements m(a.size());
  for (std::size_t e = 0; e < a.size(); ++e)
    for (std::size_t r = 0; r < a.size(); ++r)
      if (a.measures(e, r)) {
        const double s = (p - a.emitters[e]).norm() + (p - a.receivers[r]).norm();
        m.power(Eigen::Index(e), Eigen::Index(r)) = g / (s * s);
      }
  return m;
}

const std::vector<Vec3> kProbe = {{0.005, 0.008, 0.03}, {-0.012, 0.004, 0.025}, {0.009, -0.011, 0.042}, {-0.004, -0.007, 0.035}};

const char* kParts = R"(units = "cm"
[[emitters]]
name = "L1"
position = [2.0, 0.0, 0.0]
exponent = 3.0
[[emitters]]
name = "L2"
position = [-1.0, 1.7, 0.0]
[[receivers]]
name = "PD"
position = [0.0, 0.0, 0.0]
area = 0.04
[[receivers]]
name = "PD2"
position = [0.0, -1.5, 0.0]
[object]
shape = "sphere"
radius = 0.5
position = [0.5, 0.8, 3.0]
)";

}  // namespace

TEST(SeparateParts, ParsedAsLonePartsWithTheirOwnKeys) {
  const scenes::SceneDesc d = scenes::parseSceneString(kParts, "parts.toml");
  ASSERT_EQ(d.sensors.size(), 4u);
  EXPECT_EQ(d.sensors[0].part, scenes::SensorPart::Emitter);
  EXPECT_EQ(d.sensors[2].part, scenes::SensorPart::Receiver);
  EXPECT_DOUBLE_EQ(d.sensors[0].emitter.exponent(), 3.0);
  EXPECT_DOUBLE_EQ(d.sensors[1].emitter.exponent(), 1.0);  // the [emitter] default
  EXPECT_NEAR(d.sensors[2].receiver.area_m2(), 4e-6, 1e-18);
  EXPECT_EQ(d.pairCount(), 4u);  // pairs = "all": 2 emitters x 2 receivers
  EXPECT_TRUE(d.measured(0, 2) && d.measured(1, 3));
  EXPECT_FALSE(d.measured(0, 1) || d.measured(2, 3) || d.measured(2, 0) || d.measured(0, 0));
  const localizer::Array a = studies::arrayOf(d);
  EXPECT_EQ(a.pairCount(), 4u);
  EXPECT_FALSE(a.colocated(1e-12));
}

TEST(SeparateParts, AnExplicitPairsListIsWhatIsMeasured) {
  const std::string toml = std::string("pairs = [[\"L1\", \"PD\"], [\"L2\", \"PD\"], [\"L2\", \"PD2\"]]\n") + kParts;
  const scenes::SceneDesc d = scenes::parseSceneString(toml, "parts.toml");
  EXPECT_EQ(d.pairCount(), 3u);
  EXPECT_TRUE(d.measured(0, 2));
  EXPECT_FALSE(d.measured(0, 3));
  // The simulation writes exactly those rows.
  const studies::SimulationResult r = studies::simulate(d, {});
  const std::string csv = studies::measurementsCsv(d, r);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);  // header + 3 rows
  EXPECT_EQ(csv.find("L1,PD2"), std::string::npos);
  EXPECT_TRUE(std::isnan(r.power(0, 0 * 4 + 3)));
}

TEST(SeparateParts, BadPartsAndPairsAreNamedWithFileLineAndKey) {
  const std::string base = kParts;
  EXPECT_NE(errorOf("pairs = [[\"PD\", \"L1\"]]\n" + base).find("parts.toml:1:10: pairs[0] \"PD\" is a receiver, not an emitter"),
            std::string::npos)
      << errorOf("pairs = [[\"PD\", \"L1\"]]\n" + base);
  EXPECT_NE(errorOf("pairs = [[\"L1\", \"XX\"]]\n" + base).find("pairs[0] receiver \"XX\" is not a sensor or receiver of the scene"),
            std::string::npos);
  EXPECT_NE(errorOf("pairs = [[\"L1\", \"PD\"], [\"L1\", \"PD\"], [\"L2\", \"PD\"]]\n" + base).find("pairs[1] lists the pair L1 -> PD twice"),
            std::string::npos);
  EXPECT_NE(errorOf("pairs = \"some\"\n" + base).find("pairs must be \"all\" or a list"), std::string::npos);
  EXPECT_NE(errorOf("pairs = [[\"L1\", \"PD\"]]\n" + base).find("at least three measured (emitter, receiver) pairs are needed (got 1)"),
            std::string::npos);
  std::string area = base;
  area.replace(area.find("exponent = 3.0"), 14, "area = 3.0");
  EXPECT_NE(errorOf(area).find("parts.toml:5:1: unknown key emitters[0].area"), std::string::npos) << errorOf(area);
  std::string twice = base;
  twice.replace(twice.find("name = \"PD2\""), 12, "name = \"L1\"");
  EXPECT_NE(errorOf(twice).find("receivers[1].name duplicates the name of emitters[0] (\"L1\")"), std::string::npos) << errorOf(twice);
}

// ml recovers the position from ideal readings to 1e-9 m with the gain known, and with it
// unknown where the layout is identifiable; the co-located closed forms are unsupported.
TEST(SeparateParts, IdealReadingsGiveThePositionOnTheShippedLayouts) {
  const localizer::Method& ml = *localizer::findMethod("ml");
  for (const char* scene : {"scenes/tri-1pd.toml", "scenes/1led-4pd.toml"}) {
    SCOPED_TRACE(scene);
    const localizer::Array a = studies::arrayOf(scenes::parseSceneFile(src(scene)));
    const double g = 2.5;
    for (const Vec3& p : kProbe) {
      const localizer::Measurements m = idealReadings(a, p, g);
      localizer::Options known;
      known.gain = g;
      const localizer::Estimate ek = ml.locate(a, m, known);
      ASSERT_EQ(ek.status, localizer::Status::Ok) << ek.note;
      EXPECT_LT((ek.position - p).norm(), 1e-9);
      const localizer::Estimate eu = ml.locate(a, m, localizer::Options{});
      const bool identifiable =
          localizer::relativeSingularValue(localizer::idealLogJacobian(a, localizer::ForwardModel::Sum, p, true, [&](std::size_t e, std::size_t r) {
            return a.measures(e, r);
          })) >= localizer::kRankThreshold;
      if (a.pairCount() < 4) {
        EXPECT_EQ(eu.status, localizer::Status::Insufficient);  // 3 readings, 4 unknowns
      } else {
        ASSERT_TRUE(identifiable);
        ASSERT_EQ(eu.status, localizer::Status::Ok) << eu.note;
        EXPECT_LT((eu.position - p).norm(), 1e-9);
        EXPECT_NEAR(eu.scale, g, 1e-6 * g);
      }
      for (const char* cf : {"spheroid", "sphere", "trilateration", "selig"})
        EXPECT_EQ(localizer::findMethod(cf)->locate(a, m, known).status, localizer::Status::Unsupported) << cf;
    }
  }
}

// Hanebeck's derivation (001 eq. 1) has an emitter and a receiver as the foci: on one LED with
// four photodiodes it locates exactly with the gain known.
TEST(SeparateParts, HanebeckUsesTheExactFoci) {
  const localizer::Array a = studies::arrayOf(scenes::parseSceneFile(src("scenes/1led-4pd.toml")));
  for (const Vec3& p : kProbe) {
    localizer::Options known;
    known.gain = 1.0;
    const localizer::Estimate e = localizer::findMethod("hanebeck")->locate(a, idealReadings(a, p, 1.0), known);
    ASSERT_EQ(e.status, localizer::Status::Ok) << e.note;
    EXPECT_LT((e.position - p).norm(), 1e-9);
  }
}

// The co-located closed forms refuse a separate-part layout and name the methods that can run
// on it: hanebeck only where it can (with one LED, only with the gain known), ml always.
TEST(SeparateParts, ClosedFormsRefusingALayoutNameWhatCanRunOnIt) {
  const localizer::Array a = studies::arrayOf(scenes::parseSceneFile(src("scenes/1led-4pd.toml")));
  const localizer::Measurements m = idealReadings(a, kProbe[0], 1.0);
  localizer::Options known;
  known.gain = 1.0;
  for (const char* cf : {"spheroid", "sphere", "trilateration", "selig"}) {
    SCOPED_TRACE(cf);
    const localizer::Estimate u = localizer::findMethod(cf)->locate(a, m, localizer::Options{});
    EXPECT_EQ(u.status, localizer::Status::Unsupported);
    EXPECT_NE(u.note.find("use ml (hanebeck needs readings of four or more emitters with the gain unknown; 1 has any)"), std::string::npos)
        << u.note;
    EXPECT_EQ(localizer::findMethod("hanebeck")->locate(a, m, localizer::Options{}).status, localizer::Status::Insufficient);
    const localizer::Estimate k = localizer::findMethod(cf)->locate(a, m, known);
    EXPECT_NE(k.note.find("use hanebeck or ml"), std::string::npos) << k.note;
    EXPECT_EQ(localizer::findMethod("hanebeck")->locate(a, m, known).status, localizer::Status::Ok);
  }
  // A photodiode 5 mm above the others: hanebeck's planar array is gone, gain known or not.
  const localizer::Array raised =
      studies::arrayOf(scenes::parseSceneFile(src("scenes/1led-4pd.toml"), {"receivers[0].position=[2.0, 2.0, 0.5]"}));
  const localizer::Measurements mr = idealReadings(raised, kProbe[0], 1.0);
  const localizer::Estimate r = localizer::findMethod("sphere")->locate(raised, mr, known);
  EXPECT_NE(r.note.find("use ml (hanebeck needs a planar array)"), std::string::npos) << r.note;
  EXPECT_EQ(localizer::findMethod("hanebeck")->locate(raised, mr, known).status, localizer::Status::Degenerate);
}

// On a mirror plane of the photodiode square through the lone LED (x = 0 or y = 0) the
// mirrored photodiodes give two symmetric readings for three symmetric unknowns (the in-plane
// coordinate, z and the gain): the Jacobian's relative singular value is 0 there, and ml says
// so instead of returning a point. On the diagonals (a mirror that fixes two photodiodes) three
// symmetric readings meet three symmetric unknowns: identifiable.
TEST(SeparateParts, OnTheMirrorPlanesThroughTheLoneLedTheGainIsNotIdentifiable) {
  const localizer::Array a = studies::arrayOf(scenes::parseSceneFile(src("scenes/1led-4pd.toml")));
  auto rs = [&](const Vec3& p) {
    return localizer::relativeSingularValue(
        localizer::idealLogJacobian(a, localizer::ForwardModel::Sum, p, true, [&](std::size_t e, std::size_t r) { return a.measures(e, r); }));
  };
  for (const Vec3& p : {Vec3(0, 0, 0.03), Vec3(0.015, 0, 0.035), Vec3(0, -0.008, 0.025)}) {
    EXPECT_LT(rs(p), localizer::kRankThreshold) << p.transpose();
    const localizer::Estimate e = localizer::findMethod("ml")->locate(a, idealReadings(a, p, 1.0), localizer::Options{});
    EXPECT_NE(e.status, localizer::Status::Ok) << p.transpose();
  }
  EXPECT_GT(rs(Vec3(0.012, 0.012, 0.03)), 1e-5);  // a diagonal
  EXPECT_GT(rs(kProbe[0]), 1e-5);
}

// The CRLB of the measured pairs against a Fisher matrix from central differences of
// 000 eq. 1 (relative noise 1 %): F = sum over pairs of grad(g f) grad(g f)^T / sigma^2.
TEST(SeparateParts, CrlbMatchesAFiniteDifferenceFisherMatrix) {
  for (const char* scene : {"scenes/tri-1pd.toml", "scenes/1led-4pd.toml"}) {
    SCOPED_TRACE(scene);
    const localizer::Array a = studies::arrayOf(scenes::parseSceneFile(src(scene)));
    localizer::NoiseModel noise;
    noise.rel = 0.01;
    const double g = 1.7;
    for (const bool unknown : {false, true}) {
      if (unknown && a.pairCount() < 4) continue;
      const Vec3 p = kProbe[0];
      const int d = unknown ? 4 : 3;
      Eigen::MatrixXd F = Eigen::MatrixXd::Zero(d, d);
      auto power = [&](const Eigen::Vector4d& x, std::size_t e, std::size_t r) {
        const Vec3 q = x.head<3>();
        const double s = (q - a.emitters[e]).norm() + (q - a.receivers[r]).norm();
        return std::exp(x(3)) / (s * s);
      };
      for (std::size_t e = 0; e < a.size(); ++e)
        for (std::size_t r = 0; r < a.size(); ++r) {
          if (!a.measures(e, r)) continue;
          Eigen::Vector4d x0;
          x0 << p.x(), p.y(), p.z(), std::log(g);
          Eigen::VectorXd grad(d);
          for (int k = 0; k < d; ++k) {
            const double h = k < 3 ? 1e-7 : 1e-6;
            Eigen::Vector4d xp = x0, xm = x0;
            xp(k) += h, xm(k) -= h;
            grad(k) = (power(xp, e, r) - power(xm, e, r)) / (2 * h);
          }
          const double sigma = 0.01 * power(x0, e, r);
          F += grad * grad.transpose() / (sigma * sigma);
        }
      const Eigen::Matrix3d cov = F.inverse().topLeftCorner<3, 3>();
      const localizer::Crlb c = localizer::cramerRao(a, p, localizer::ForwardModel::Sum, g, noise, unknown);
      ASSERT_TRUE(c.ok) << c.note;
      EXPECT_LT((c.cov - cov).norm(), 1e-5 * cov.norm()) << "gain " << (unknown ? "unknown" : "known");
    }
  }
}

namespace {

// The [[sensors]] scene of the same geometry: sensor i has its emitter at emitterAt[i] and its
// receiver at receiverAt[i] (offsets from the sensor's position), so its self pair is the pair
// (emitterAt[i], receiverAt[i]) of the separate-parts scene.
std::string colocatedEquivalent(const std::vector<Vec3>& emitterAt, const std::vector<Vec3>& receiverAt, const std::string& material) {
  std::string t = "units = \"cm\"\n[emitter]\nintensity = 1.0\nexponent = 1.0\n[receiver]\narea = 0.01\nexponent = 1.0\n";
  auto v = [](const Vec3& x) {
    char b[128];
    std::snprintf(b, sizeof b, "[%.17g, %.17g, %.17g]", x.x() * 100, x.y() * 100, x.z() * 100);
    return std::string(b);
  };
  for (std::size_t i = 0; i < emitterAt.size(); ++i) {
    const Vec3 mid = 0.5 * (emitterAt[i] + receiverAt[i]);  // distinct when the emitters or the receivers are
    t += "[[sensors]]\nname = \"S" + std::to_string(i) + "\"\nposition = " + v(mid) + "\nemitter_offset = " +
         v(emitterAt[i] - mid) + "\nreceiver_offset = " + v(receiverAt[i] - mid) + "\n";
  }
  t += "[object]\nshape = \"sphere\"\nradius = 0.5\nposition = [0.5, 0.8, 3.0]\n" + material;
  return t;
}

}  // namespace

TEST(SeparateParts, RayTracedPowersEqualTheColocatedScenesOfTheSameGeometry) {
  for (const char* scene : {"scenes/tri-1pd.toml", "scenes/1led-4pd.toml"}) {
    for (const bool lambert : {false, true}) {
      SCOPED_TRACE(std::string(scene) + (lambert ? " lambert" : " mirror"));
      const std::string material = lambert ? "[material]\nmodel = \"lambert\"\nreflectance = 0.5\n" : "[material]\nmodel = \"mirror\"\nreflectance = 0.9\n";
      const std::vector<std::string> ov = {lambert ? "material.model=\"lambert\"" : "material.model=\"mirror\"",
                                           lambert ? "material.reflectance=0.5" : "material.reflectance=0.9", "simulation.samples=20000"};
      const scenes::SceneDesc d = scenes::parseSceneFile(src(scene), ov);
      std::vector<std::pair<std::size_t, std::size_t>> pairs;
      std::vector<Vec3> em, re;
      for (std::size_t e = 0; e < d.sensors.size(); ++e)
        for (std::size_t r = 0; r < d.sensors.size(); ++r)
          if (d.measured(e, r)) {
            pairs.push_back({e, r});
            em.push_back(d.sensors[e].emitterPosition());
            re.push_back(d.sensors[r].receiverPosition());
          }
      const scenes::SceneDesc c = scenes::parseSceneString(colocatedEquivalent(em, re, material), "equivalent.toml", {"simulation.samples=20000"});
      studies::SimulateOptions so;
      so.model = scenes::SimulationModel::Raytrace;
      const studies::SimulationResult rs = studies::simulate(d, so), rc = studies::simulate(c, so);
      const std::size_t n = d.sensors.size(), nc = c.sensors.size();
      for (std::size_t k = 0; k < pairs.size(); ++k) {
        const double P = rs.power(0, Eigen::Index(pairs[k].first * n + pairs[k].second));
        const double Q = rc.power(0, Eigen::Index(k * nc + k));
        ASSERT_GT(P, 0);
        if (!lambert) {
          EXPECT_NEAR(P, Q, 1e-12 * Q);  // the deterministic glint of the analytic sphere
        } else {
          const double s = std::hypot(rs.stderr_(0, Eigen::Index(pairs[k].first * n + pairs[k].second)), rc.stderr_(0, Eigen::Index(k * nc + k)));
          ASSERT_GT(s, 0);
          EXPECT_LT(s, 0.05 * Q);  // a comparison that can fail
          EXPECT_LT(std::abs(P - Q), 4 * s) << "pair " << k << ": " << P << " vs " << Q << " (combined stderr " << s << ")";
        }
      }
    }
  }
}

// The calibrated localiser on separate parts: three LEDs and one photodiode with the gain known
// (3 readings, 3 unknowns) and one LED with four photodiodes, each calibrated on its mirror
// sphere; at a calibration node the table reproduces the traced readings, so the estimate is
// the node (to the LM's tolerance).
TEST(SeparateParts, TheCalibratedLocaliserTakesExactlyDeterminedReadings) {
  for (const auto& [scene, known] : {std::pair<const char*, bool>{"scenes/tri-1pd.toml", true}, {"scenes/1led-4pd.toml", false}}) {
    SCOPED_TRACE(scene);
    const scenes::SceneDesc d = scenes::parseSceneFile(src(scene), {"calibration.grid.steps=[3, 3, 3]"});
    studies::CalibrateOptions o;
    o.gainKnown = known;
    const studies::CalibrationResult c = studies::runCalibration(d, o);
    EXPECT_EQ(c.usable, d.pairCount());
    const std::string path = (std::filesystem::temp_directory_path() / ("glint_parts_" + std::to_string(::getpid()) + ".json")).string();
    studies::writeCalibratedModel(c, path);
    const localizer::CalibratedModel back = localizer::loadCalibratedModel(path);  // through the file: its reader's checks too
    std::filesystem::remove(path);
    const localizer::Array a = studies::arrayOf(d);
    // A node off the planes x = 0 and y = 0 of the 3 x 3 x 3 grid: on those mirror planes of the
    // square through the lone LED the gain is not identifiable (OnTheMirrorPlanesThroughTheLoneLed...).
    const std::size_t node = 9;
    const std::size_t n = a.size();
    localizer::Measurements m(n);
    for (std::size_t k = 0; k < n * n; ++k)
      if (a.measures(k / n, k % n)) m.power(Eigen::Index(k / n), Eigen::Index(k % n)) = c.data.power(Eigen::Index(node), Eigen::Index(k));
    localizer::Options opt;
    if (known) opt.gain = 1.0;
    const localizer::Estimate e = localizer::locateCalibrated(back, a, m, opt);
    ASSERT_EQ(e.status, localizer::Status::Ok) << e.note;
    EXPECT_LT((e.position - c.data.positions[node]).norm(), 1e-6);
  }
}
