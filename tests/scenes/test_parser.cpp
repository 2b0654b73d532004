// The scene contract: values, units, defaults, overrides, and one test per input error
// (the message names file, line, column and key).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "glint/optics/error.h"
#include "glint/optics/sampling.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_parser.h"

#include <fstream>
#include "test_util.h"

using namespace glint;
using namespace glint::scenes;

namespace {

const char* kBase = R"(units = "cm"
[[sensors]]
name = "F1"
position = [3.0, 2.0, 0.0]
[[sensors]]
name = "F2"
position = [9.0, 5.0, 0.0]
[[sensors]]
name = "F3"
position = [6.0, 10.0, 0.0]
[[sensors]]
name = "F4"
position = [2.0, 9.0, 0.0]
[object]
shape = "sphere"
radius = 0.5
position = [5.0, 4.0, 3.0]
)";

std::string errorOf(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parseSceneString(text, "bad.toml", overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

#define EXPECT_CONTAINS(hay, needle) EXPECT_NE(std::string(hay).find(needle), std::string::npos) << (hay)

}  // namespace

TEST(Parser, UnitsAndDefaults) {
  const SceneDesc d = parseSceneString(kBase, "ok.toml");
  ASSERT_EQ(d.sensors.size(), 4u);
  EXPECT_EQ(d.sensors[1].position_m, Vec3(0.09, 0.05, 0.0));
  EXPECT_EQ(d.object.position_m, Vec3(0.05, 0.04, 0.03));
  EXPECT_DOUBLE_EQ(d.object.radius_m(), 0.005);
  EXPECT_EQ(d.sensors[0].normal, Vec3::UnitZ());
  EXPECT_DOUBLE_EQ(d.sensors[0].emitter.intensity_W_sr(), 1.0);
  EXPECT_DOUBLE_EQ(d.sensors[0].emitter.exponent(), 1.0);
  EXPECT_DOUBLE_EQ(d.sensors[0].receiver.area_m2(), 1e-6);
  EXPECT_EQ(d.positions.size(), 1u);
  EXPECT_EQ(d.simulation.model, SimulationModel::IdealSum);
  EXPECT_EQ(d.simulation.seed, 1u);
  EXPECT_TRUE(d.warnings.empty());
}

TEST(Parser, AreaInSquareUnitsAndPerSensorOverrides) {
  const std::string text = std::string(kBase) + R"(
[emitter]
half_angle_deg = 60.0
cutoff_deg = 80.0
[receiver]
area = 0.04
)" + R"(
)";
  // Per-sensor override: F2's emitter gets its own exponent; the cutoff stays the default.
  std::string t2 = text;
  t2.replace(t2.find("name = \"F2\""), 11, "name = \"F2\"\nemitter = { exponent = 4.0, radius = 0.1 }");
  const SceneDesc d = parseSceneString(t2, "ok.toml");
  EXPECT_NEAR(d.sensors[0].emitter.exponent(), 1.0, 1e-12);  // half angle 60 -> m = 1
  EXPECT_DOUBLE_EQ(d.sensors[1].emitter.exponent(), 4.0);
  EXPECT_NEAR(radToDeg(d.sensors[1].emitter.cutoff_rad()), 80.0, 1e-12);
  EXPECT_DOUBLE_EQ(d.sensors[1].emitter.radius_m(), 0.001);
  EXPECT_DOUBLE_EQ(d.sensors[0].receiver.area_m2(), 4e-6);  // 0.04 cm^2
}

TEST(Parser, GridOrderXFastest) {
  const std::string text = std::string(kBase) + R"(
[positions]
grid = { min = [0.0, 0.0, 1.0], max = [10.0, 10.0, 5.0], steps = [11, 3, 2] }
)";
  const SceneDesc d = parseSceneString(text, "ok.toml");
  ASSERT_EQ(d.positions.size(), 66u);
  EXPECT_EQ(d.positions.at(0), Vec3(0.0, 0.0, 0.01));
  EXPECT_EQ(d.positions.at(1), Vec3(0.01, 0.0, 0.01));
  EXPECT_EQ(d.positions.at(3), Vec3(0.03, 0.0, 0.01));   // exactly the double nearest 0.03
  EXPECT_EQ(d.positions.at(11), Vec3(0.0, 0.05, 0.01));
  EXPECT_EQ(d.positions.at(33), Vec3(0.0, 0.0, 0.05));
  EXPECT_EQ(d.positions.at(65), Vec3(0.1, 0.1, 0.05));
}

TEST(Parser, ListAndOverrides) {
  const std::string text = std::string(kBase) + R"(
[positions]
list = [[5.0, 4.0, 3.0], [4.0, 3.5, 2.0]]
)";
  const SceneDesc d = parseSceneString(text, "ok.toml",
                                       {"object.radius=0.3", "object.position=[7.0,8.0,4.0]", "simulation.model=raytrace",
                                        "sensors[2].name=\"G3\"", "simulation.seed=42"});
  EXPECT_DOUBLE_EQ(d.object.radius_m(), 0.003);
  EXPECT_EQ(d.object.position_m, Vec3(0.07, 0.08, 0.04));
  EXPECT_EQ(d.simulation.model, SimulationModel::Raytrace);
  EXPECT_EQ(d.sensors[2].name, "G3");
  EXPECT_EQ(d.simulation.seed, 42u);
  EXPECT_EQ(d.positions.size(), 2u);
  EXPECT_EQ(d.positions.at(1), Vec3(0.04, 0.035, 0.02));
}

TEST(Parser, TheIssueExampleParses) {
  // The documented example (docs/scene-format.md) parses: irrelevant keys only warn.
  const SceneDesc d = parseSceneFile(std::string(GLINT_SOURCE_DIR) + "/scenes/reference.toml");
  EXPECT_EQ(d.sensors.size(), 1u + 3u);
  EXPECT_EQ(d.material.model, MaterialModel::Mirror);
  EXPECT_FALSE(d.warnings.empty());
}

TEST(ParserErrors, Syntax) {
  const auto e = errorOf("units = \"cm\"\n[object\nshape = 1\n");
  EXPECT_CONTAINS(e, "bad.toml:2:");
  EXPECT_CONTAINS(e, "syntax error");
}

TEST(ParserErrors, UnknownKeySuggestsNearest) {
  std::string t = kBase;
  t.replace(t.find("radius = 0.5"), 12, "radiuss = 0.5\nradius = 0.5");
  const auto e = errorOf(t);
  EXPECT_CONTAINS(e, "bad.toml:16:1: unknown key object.radiuss (did you mean object.radius?)");
}

TEST(ParserErrors, UnknownTopLevelTable) {
  const auto e = errorOf(std::string(kBase) + "[simulaton]\nseed = 1\n");
  EXPECT_CONTAINS(e, "unknown key simulaton (did you mean simulation?)");
}

TEST(ParserErrors, RangeNamesLineColumnAndKey) {
  std::string t = kBase;
  t.replace(t.find("radius = 0.5"), 12, "radius = -1");
  EXPECT_CONTAINS(errorOf(t), "bad.toml:16:10: object.radius must be > 0 (got -1)");
}

TEST(ParserErrors, WrongType) {
  std::string t = kBase;
  t.replace(t.find("radius = 0.5"), 12, "radius = \"big\"");
  EXPECT_CONTAINS(errorOf(t), "bad.toml:16:10: object.radius must be a number (got string)");
}

TEST(ParserErrors, MissingRequiredKey) {
  std::string t = kBase;
  t.replace(t.find("shape = \"sphere\"\n"), 17, "");
  EXPECT_CONTAINS(errorOf(t), "bad.toml:14:1: object.shape is required");
  std::string t2 = kBase;
  t2.replace(t2.find("radius = 0.5\n"), 13, "");
  EXPECT_CONTAINS(errorOf(t2), "object.radius is required");
}

TEST(ParserErrors, ZeroNormal) {
  std::string t = kBase;
  t.replace(t.find("position = [9.0, 5.0, 0.0]"), 26, "position = [9.0, 5.0, 0.0]\nnormal = [0, 0, 0]");
  EXPECT_CONTAINS(errorOf(t), "bad.toml:8:10: sensors[1].normal must not be the zero vector");
}

TEST(ParserErrors, DuplicateSensorName) {
  std::string t = kBase;
  t.replace(t.find("name = \"F3\""), 11, "name = \"F1\"");
  EXPECT_CONTAINS(errorOf(t), "bad.toml:9:8: sensors[2].name duplicates the name of sensors[0] (\"F1\")");
}

TEST(ParserErrors, FewerThanThreeSensors) {
  const std::string t = "[[sensors]]\nname = \"A\"\nposition = [0, 0, 0]\n[[sensors]]\nname = \"B\"\nposition = [1, 0, 0]\n"
                        "[object]\nshape = \"sphere\"\nradius = 0.1\nposition = [0, 0, 1]\n";
  EXPECT_CONTAINS(errorOf(t), "at least three sensors are needed (got 2)");
}

TEST(ParserErrors, NonPlanarSensorsWarn) {
  std::string t = kBase;
  t.replace(t.find("position = [2.0, 9.0, 0.0]"), 26, "position = [2.0, 9.0, 0.5]");
  const SceneDesc d = parseSceneString(t, "warn.toml");
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_CONTAINS(d.warnings[0], "not all in one plane");
}

// The sensors' plane is the plane of their positions, whatever way one of them is tilted: the
// board under them, the window above them and the overlap check follow the plane, not the
// first sensor's axis.
TEST(Parser, TheSensorPlaneIsThePlaneOfThePositionsNotTheFirstAxis) {
  const std::string board = "[board]\nsize = [12.0, 12.0]\n[cover]\nelevation = 0.2\nthickness = 0.1\n";
  const SceneDesc flat = parseSceneString(std::string(kBase) + board, "flat.toml");
  EXPECT_EQ(flat.board->normal, Vec3::UnitZ());  // exactly the common normal
  EXPECT_EQ(sensorPlaneRect(flat).normal, Vec3::UnitZ());
  // F1 tilted 30 deg towards +x: the positions still lie in z = 0.
  const std::vector<std::string> tilt = {"sensors[0].normal=[0.5, 0.0, 0.8660254037844386]"};
  const SceneDesc t = parseSceneString(std::string(kBase) + board, "tilt.toml", tilt);
  EXPECT_NEAR((t.sensors[0].normal - Vec3(0.5, 0, std::sqrt(0.75))).norm(), 0, 1e-15);
  EXPECT_NEAR((t.board->normal - Vec3::UnitZ()).norm(), 0, 1e-12);
  EXPECT_NEAR((t.cover->normal - Vec3::UnitZ()).norm(), 0, 1e-12);
  for (const auto& s : t.sensors) EXPECT_NEAR((s.position_m - t.board->center_m).dot(t.board->normal), 0, 1e-12);  // on the board
  const SceneDesc noBoard = parseSceneString(kBase, "tilt.toml", tilt);
  EXPECT_NEAR((sensorPlaneRect(noBoard).normal - Vec3::UnitZ()).norm(), 0, 1e-12);
  // The overlap check measures heights from that plane: a ball 1 cm up at x = 1 cm clears it
  // (measured from F1's tilted axis it would reach 1.6 cm below).
  const scenes::SceneDesc low = parseSceneString(kBase, "low.toml", {tilt[0], "object.position=[1.0, 4.0, 1.0]"});
  EXPECT_TRUE(planeCuts(low, buildObject(low, 0)).empty());
  // Sensors facing down from a ceiling: the plane's normal faces down with them.
  std::vector<std::string> down;
  for (int i = 0; i < 4; ++i) down.push_back("sensors[" + std::to_string(i) + "].normal=[0.0, 0.0, -1.0]");
  down.push_back("object.position=[5.0, 4.0, -3.0]");
  down.push_back("sensors[0].normal=[0.0, 0.3, -0.9539392014169456]");  // the plane's fit, oriented by the normals
  EXPECT_NEAR((sensorPlaneRect(parseSceneString(kBase, "down.toml", down)).normal + Vec3::UnitZ()).norm(), 0, 1e-12);
  // A board tilted 20 deg about x, its sensors facing out of it: that plane.
  const Vec3 m(0, -std::sin(20 * kPi / 180), std::cos(20 * kPi / 180));
  std::vector<std::string> slope;
  const double xy[4][2] = {{3, 2}, {9, 5}, {6, 10}, {2, 9}};
  char buf[160];
  for (int i = 0; i < 4; ++i) {
    const double z = -m.y() / m.z() * xy[i][1];  // on the plane (p . m = 0)
    std::snprintf(buf, sizeof buf, "sensors[%d].position=[%.17g, %.17g, %.17g]", i, xy[i][0], xy[i][1], z);
    slope.push_back(buf);
    std::snprintf(buf, sizeof buf, "sensors[%d].normal=[%.17g, %.17g, %.17g]", i, i == 1 ? 0.3 : 0.0, m.y(), m.z());
    slope.push_back(buf);
  }
  slope.push_back("object.position=[5.0, 4.0, 8.0]");
  EXPECT_NEAR((sensorPlaneRect(parseSceneString(kBase, "slope.toml", slope)).normal - m).norm(), 0, 1e-12);
  // Collinear positions fix no plane: the mean of the normals.
  std::vector<SensorDesc> line(3);
  for (int i = 0; i < 3; ++i) line[std::size_t(i)].position_m = Vec3(0.01 * i, 0, 0);
  line[0].normal = Vec3(0.6, 0, 0.8);
  EXPECT_NEAR((sensorPlaneNormal(line) - Vec3(0.6, 0, 2.8).normalized()).norm(), 0, 1e-15);
}

TEST(ParserErrors, EmptyGrid) {
  const auto e = errorOf(std::string(kBase) +
                         "[positions]\ngrid = { min = [0.0, 0.0, 1.0], max = [1.0, 1.0, 2.0], steps = [2, 0, 2] }\n");
  EXPECT_CONTAINS(e, "bad.toml:19:");
  EXPECT_CONTAINS(e, "positions.grid.steps[1] must be >= 1: the grid is empty (got 0)");
}

TEST(ParserErrors, ExponentAndHalfAngle) {
  const auto e = errorOf(std::string(kBase) + "[emitter]\nexponent = 2.0\nhalf_angle_deg = 30.0\n");
  EXPECT_CONTAINS(e, "bad.toml:20:18: emitter.half_angle_deg cannot be given together with emitter.exponent");
}

TEST(ParserErrors, BeamsTheDoublesCannotHold) {
  // A half angle whose exponent overflows, and a table pattern's cone with no solid angle
  // (its normalisation failed an internal check: exit 1 instead of 2).
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[emitter]\nhalf_angle_deg = 1e-300\n"),
                  "bad.toml:19:18: emitter.half_angle_deg is too small: the exponent m = -ln 2 / ln cos(half angle) is beyond the doubles");
  EXPECT_NO_THROW(parseSceneString(std::string(kBase) + "[emitter]\nhalf_angle_deg = 1e-9\n", "ok.toml"));
  const std::string beam = "pattern = [[0.0, 1.0], [10.0, 0.5], [20.0, 0.0]]\ncutoff_deg = 1e-9\n";
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[emitter]\n" + beam),
                  "emitter.cutoff_deg leaves the pattern no solid angle (cos(cutoff) is 1 in double precision; got 1e-09)");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[receiver]\n" + beam),
                  "receiver.cutoff_deg leaves the pattern no solid angle (cos(cutoff) is 1 in double precision; got 1e-09)");
  EXPECT_NO_THROW(parseSceneString(std::string(kBase) + "[emitter]\nexponent = 1.0\ncutoff_deg = 1e-9\n", "ok.toml"));
  // A cutoff that is 0 in radians (it passed the range check in degrees).
  for (const char* part : {"emitter", "receiver"})
    EXPECT_CONTAINS(errorOf(std::string(kBase) + "[" + part + "]\ncutoff_deg = 5e-324\n"),
                    std::string(part) + ".cutoff_deg must be in (0, 90] (got 4.94065645841247e-324: 0 in radians)");
}

TEST(ParserErrors, OverrideErrorsNameTheFlag) {
  EXPECT_CONTAINS(errorOf(kBase, {"object.radius=-1"}), "--set object.radius=-1: object.radius must be > 0 (got -1)");
  EXPECT_CONTAINS(errorOf(kBase, {"object.radiuss=1"}), "--set object.radiuss=1: unknown key object.radiuss");
  EXPECT_CONTAINS(errorOf(kBase, {"object.radius"}), "--set object.radius: expected KEY=VALUE");
  EXPECT_CONTAINS(errorOf(kBase, {"object.position=[1,2"}), "--set object.position=[1,2: the value is not a TOML value");
}

TEST(ParserErrors, MissingMeshFile) {
  std::string t = kBase;
  t.replace(t.find("shape = \"sphere\""), 16, "shape = \"mesh\"\nmesh = \"nowhere.obj\"");
  EXPECT_CONTAINS(errorOf(t), "bad.toml:16:8: object.mesh cannot open mesh file");
}

TEST(ParserErrors, BadUnitsAndEnums) {
  EXPECT_CONTAINS(errorOf(std::string("units = \"in\"\n") + (kBase + 13)), "bad.toml:1:9: units must be \"m\", \"cm\" or \"mm\"");
  std::string t = kBase;
  t.replace(t.find("\"sphere\""), 8, "\"cube\"");
  EXPECT_CONTAINS(errorOf(t), "object.shape must be one of");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[material]\nmodel = \"cone\"\nhalf_angle_deg = \"auto\"\n"),
                  "material.half_angle_deg = \"auto\" needs an icositetrahedron object");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[material]\nreflectance = 1.5\n"),
                  "material.reflectance must be in [0, 1] (got 1.5)");
}

TEST(Parser, EditDistance) {
  EXPECT_EQ(editDistance("radius", "radiuss"), 1u);
  EXPECT_EQ(editDistance("", "abc"), 3u);
  EXPECT_EQ(editDistance("kitten", "sitting"), 3u);
}

TEST(Parser, MeshUnitsScaleAnchorAndRotation) {
  // A 10 x 20 x 30 mm box corner at the origin: mesh_units = "mm", scale = 2 gives a
  // 2 x 4 x 6 cm box in metres; anchor bbox-center puts its centre at object.position.
  const std::string dir = ::testing::TempDir();
  {
    std::ofstream f(dir + "/box.obj");
    f << "v 0 0 0\nv 10 0 0\nv 10 20 0\nv 0 20 0\nv 0 0 30\nv 10 0 30\nv 10 20 30\nv 0 20 30\n"
         "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
  }
  std::string t = kBase;
  t.replace(t.find("shape = \"sphere\"\nradius = 0.5"), 29,
            "shape = \"mesh\"\nmesh = \"box.obj\"\nmesh_units = \"mm\"\nscale = 2.0\nanchor = \"bbox-center\"\nrotation_deg = [0.0, 0.0, 90.0]");
  const SceneDesc d = parseSceneString(t, dir + "/scene.toml");
  const ObjectGeometry g = buildObject(d);
  const TriangleMesh m = g.placed(d.positions.at(0));
  const Vec3 size = m.bboxMax() - m.bboxMin();
  // Rotated 90 degrees about z: x and y extents swap.
  EXPECT_NEAR(size.x(), 0.04, 1e-12);
  EXPECT_NEAR(size.y(), 0.02, 1e-12);
  EXPECT_NEAR(size.z(), 0.06, 1e-12);
  EXPECT_NEAR((0.5 * (m.bboxMin() + m.bboxMax()) - Vec3(0.05, 0.04, 0.03)).norm(), 0.0, 1e-12);
}

TEST(Parser, GapAndCalibrationSweeps) {
  // [gap] and [calibration] take [positions]' list/grid keys; absent, both fall back to it.
  const SceneDesc plain = parseSceneString(kBase, "ok.toml");
  EXPECT_EQ(&plain.gapSweep(), &plain.positions);
  EXPECT_EQ(&plain.calibrationSweep(), &plain.positions);
  EXPECT_FALSE(plain.calibrationSamples.has_value());
  const std::string text = std::string(kBase) + R"(
[gap]
list = [[5.0, 4.0, 3.0], [6.0, 5.0, 4.0]]
[calibration]
grid = { min = [3.0, 3.0, 2.0], max = [8.0, 9.0, 6.0], steps = [6, 7, 5] }
samples = 5000
)";
  const SceneDesc d = parseSceneString(text, "ok.toml");
  EXPECT_EQ(d.positions.size(), 1u);
  ASSERT_EQ(d.gapSweep().size(), 2u);
  EXPECT_EQ(d.gapSweep().at(1), Vec3(0.06, 0.05, 0.04));
  EXPECT_EQ(d.calibrationSweep().size(), 210u);
  EXPECT_TRUE(d.calibrationSweep().isGrid());
  EXPECT_EQ(*d.calibrationSamples, 5000);
  // Errors name the table and key.
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[gap]\nlsit = [[1.0, 1.0, 1.0]]\n"), "unknown key gap.lsit (did you mean gap.list?)");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[gap]\n"), "gap needs gap.list or gap.grid");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[calibration]\ngrid = { min = [0.0, 0.0, 1.0], max = [1.0, 1.0, 1.0], steps = [0, 1, 1] }\n"),
                  "calibration.grid.steps[0] must be >= 1");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[calibration]\nsamples = 0\n"), "bad.toml:19:11: calibration.samples must be >= 1");
  // A sweep position on a sensor: the sweep's key, and the position in the scene's unit.
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[gap]\nlist = [[5.0, 4.0, 3.0], [3.0, 2.0, 0.0]]\n"),
                  "bad.toml:18:1: gap: position 1 (3, 2, 0) cm coincides with a sensor (F1)");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[calibration]\ngrid = { min = [1.0, 0.0, 0.0], max = [3.0, 2.0, 1.0], steps = [3, 2, 2] }\n"),
                  ": calibration: position 5 (3, 2, 0) cm coincides with a sensor (F1)");
}

// Normals are scaled before they are normalised: huge or tiny components neither overflow
// nor underflow the norm.
TEST(Parser, NormalsOfExtremeMagnitudeNormalise) {
  const SceneDesc big = parseSceneString(kBase, "ok.toml", {"sensors[0].normal=[-1e300, 0.0, 1e300]"});
  EXPECT_NEAR(big.sensors[0].normal.x(), -std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(big.sensors[0].normal.z(), std::sqrt(0.5), 1e-15);
  const SceneDesc tiny = parseSceneString(kBase, "ok.toml", {"sensors[0].normal=[0.0, 1e-310, 0.0]"});
  EXPECT_EQ(tiny.sensors[0].normal, Vec3::UnitY());
}

// Validation is linear in the sensor count: 4000 sensors on a spiral parse at once (the
// pairwise checks took seconds at 10^4). The count of sensors, not the time, is asserted.
TEST(Parser, ManySensors) {
  std::string text = "units = \"cm\"\n[object]\nshape = \"sphere\"\nradius = 0.5\nposition = [0.0, 0.0, 30.0]\n";
  for (int i = 0; i < 4000; ++i) {
    const double r = 1.0 + 0.01 * i, a = 0.1 * i;
    char b[160];
    std::snprintf(b, sizeof b, "[[sensors]]\nname = \"S%d\"\nposition = [%.9f, %.9f, 0.0]\n", i, r * std::cos(a), r * std::sin(a));
    text += b;
  }
  const SceneDesc d = parseSceneString(text, "many.toml");
  EXPECT_EQ(d.sensors.size(), 4000u);
  EXPECT_TRUE(d.warnings.empty());
}

TEST(Parser, NamedMaterialsMixturesAndMeasuredTables) {
  const std::string named = std::string(kBase) + R"(material = "skin"
[materials.skin]
model = "mixture"
components = [ { model = "lambert", reflectance = 0.5, weight = 0.8 },
               { model = "phong", reflectance = 0.6, exponent = 30.0, weight = 0.2 } ]
[materials.gloss]
model = "phong"
reflectance = 0.9
exponent = 100.0
[materials.spare]
model = "lambert"
[board]
size = [10.0, 10.0]
material = "gloss"
)";
  const SceneDesc d = parseSceneString(named, "t.toml");
  EXPECT_EQ(d.material.model, MaterialModel::Mixture);
  EXPECT_EQ(d.material.name, "skin");
  ASSERT_EQ(d.material.components.size(), 2u);
  EXPECT_EQ(d.material.components[1].model, MaterialModel::Phong);
  EXPECT_DOUBLE_EQ(d.material.components[1].exponent, 30.0);
  EXPECT_DOUBLE_EQ(d.material.weights[0], 0.8);
  EXPECT_DOUBLE_EQ(d.material.reflectance, 0.8 * 0.5 + 0.2 * 0.6);
  ASSERT_TRUE(d.board);
  EXPECT_EQ(d.board->material.model, MaterialModel::Phong);
  EXPECT_DOUBLE_EQ(d.board->material.exponent, 100.0);
  const optics::Brdf brdf = d.material.brdf();
  const auto* mix = std::get_if<optics::MixtureBrdf>(&brdf);
  ASSERT_TRUE(mix);
  EXPECT_EQ(mix->components.size(), 2u);
  bool warned = false;
  for (const auto& w : d.warnings) warned = warned || w.find("[materials.spare] is not used") != std::string::npos;
  EXPECT_TRUE(warned);

  EXPECT_CONTAINS(errorOf(named, {"object.material=\"skn\""}), "object.material names no [materials.skn] table (defined: gloss, skin, spare)");
  EXPECT_CONTAINS(errorOf(named, {"material.model=\"lambert\""}), "[material] cannot be given together with object.material (bad.toml:");
  EXPECT_CONTAINS(errorOf(named, {"object.material=1"}), "object.material must be the name of a [materials.NAME] table (got integer)");
  EXPECT_CONTAINS(errorOf(named, {"materials.skin.components=[{model=\"mirror\",weight=1.0}]"}),
                  "materials.skin.components[0].model must be lambert, phong, cone or measured");
  EXPECT_CONTAINS(errorOf(named, {"materials.skin.components=[{model=\"lambert\",reflectance=0.5}]"}),
                  "materials.skin.components[0].weight is required");
  EXPECT_CONTAINS(errorOf(named, {"materials.skin.components=[{model=\"lambert\",weight=2.0,reflectance=0.6}]"}),
                  "materials.skin.components reflect more light than they receive: the sum of weight x reflectance is 1.2");
  EXPECT_CONTAINS(errorOf(named, {"materials.skin.components=[{model=\"lambert\",weight=0.5,reflectanc=0.6}]"}),
                  "unknown key materials.skin.components[0].reflectanc (did you mean materials.skin.components[0].reflectance?)");
  EXPECT_CONTAINS(errorOf(named, {"materials.skin.components=[]"}), "materials.skin.components must be a non-empty array");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[material]\nmodel = \"measured\"\n"), "material.file is required (model = \"measured\")");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[material]\nmodel = \"measured\"\nfile = \"no-such.csv\"\n"),
                  "material.file cannot open");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[material]\nmodel = \"velvet\"\n"),
                  "must be one of lambert, mirror, phong, cone, measured, mixture (got \"velvet\")");
}

TEST(Parser, ShippedMeasuredTableIsTheAnalyticPhong) {
  // scenes/brdf/phong-k10.csv (scripts/make-brdf-table.py, an independent Python Phong) is
  // glint's Phong (0.6, k = 10) at every grid node of the table.
  const SceneDesc d = parseSceneFile(std::string(GLINT_SOURCE_DIR) + "/scenes/mouse4-measured.toml");
  ASSERT_EQ(d.material.model, MaterialModel::Measured);
  const optics::Brdf b = d.material.brdf();
  const optics::PhongBrdf phong{0.6, 10.0};
  const double peak = phong.eval(Vec3(0, 0, 1), Vec3(0, 0, 1));
  for (int ti = 0; ti < 90; ti += 5)
    for (int to = 0; to < 90; to += 5)
      for (int pd = 0; pd <= 180; pd += 10) {
        const Vec3 wi = optics::sphericalDirection(std::cos(degToRad(ti)), 0.3);
        const Vec3 wo = optics::sphericalDirection(std::cos(degToRad(to)), 0.3 + degToRad(pd));
        ASSERT_NEAR(optics::eval(b, wi, wo), phong.eval(wi, wo), 1e-12 * peak) << ti << " " << to << " " << pd;
      }
  EXPECT_NEAR(d.material.reflectance, 0.6, 0.01);  // albedo at normal incidence: rho for Phong
}

namespace {

// The four sensors of kBase with [[objects]] instead of [object].
std::string withObjects(const std::string& objects) {
  std::string s = kBase;
  s.resize(s.find("[object]"));
  return s + objects;
}

}  // namespace

TEST(Parser, SeveralObjectsTrackedAndFixed) {
  const std::string text = withObjects(R"(
[materials.matt]
model = "lambert"
reflectance = 0.6
[material]
model = "phong"
reflectance = 0.4
exponent = 10.0
[[objects]]
shape = "disc"
radius = 2.0
position = [5.0, 5.0, 8.0]
rotation_deg = [180.0, 0.0, 0.0]
[[objects]]
shape = "sphere"
radius = 0.5
position = [5.0, 4.0, 3.0]
material = "matt"
tracked = true
[[objects]]
shape = "trapezoidal-icositetrahedron"
radius = 1.0
position = [12.0, 4.0, 3.0]
material = "matt"
)");
  const SceneDesc d = parseSceneString(text, "t.toml");
  EXPECT_TRUE(d.objectList);
  EXPECT_EQ(d.trackedIndex, 1u);
  EXPECT_TRUE(std::holds_alternative<Sphere>(d.object.shape));
  EXPECT_EQ(d.material.model, MaterialModel::Lambert);
  EXPECT_EQ(d.material.name, "matt");
  ASSERT_EQ(d.fixedObjects.size(), 2u);
  EXPECT_EQ(d.fixedObjects[0].index, 0u);
  EXPECT_TRUE(std::holds_alternative<Disc>(d.fixedObjects[0].object.shape));
  EXPECT_NEAR(d.fixedObjects[0].object.radius_m(), 0.02, 1e-15);
  EXPECT_EQ(d.fixedObjects[0].material.model, MaterialModel::Phong);  // no `material`: the [material] table
  EXPECT_DOUBLE_EQ(d.fixedObjects[0].material.exponent, 10.0);
  EXPECT_EQ(d.fixedObjects[1].index, 2u);
  EXPECT_EQ(d.fixedObjects[1].material.name, "matt");
  // Without [positions] the tracked object's position is the sweep.
  ASSERT_EQ(d.positions.size(), 1u);
  EXPECT_LT((d.positions.at(0) - Vec3(0.05, 0.04, 0.03)).norm(), 1e-15);
  // The fixed objects are placed where they stand; the tracked one is built as [object] was.
  const ObjectGeometry g = buildObject(d, 0);
  ASSERT_EQ(g.fixed.size(), 2u);
  EXPECT_TRUE(std::holds_alternative<Sphere>(g.shape));
  for (const auto& v : g.fixed[0].mesh.vertices) EXPECT_NEAR(v.z(), 0.08, 1e-12);
  const Vec3 c1 = 0.5 * (g.fixed[1].mesh.bboxMin() + g.fixed[1].mesh.bboxMax());
  EXPECT_LT((c1 - Vec3(0.12, 0.04, 0.03)).norm(), 1e-12);
  // The first entry is tracked when none says so; an override reaches an entry by index.
  const SceneDesc d2 = parseSceneString(text, "t.toml", {"objects[1].tracked=false", "objects[0].position=[5.0,5.0,6.0]"});
  EXPECT_EQ(d2.trackedIndex, 0u);
  EXPECT_TRUE(std::holds_alternative<Disc>(d2.object.shape));
  ASSERT_EQ(d2.fixedObjects.size(), 2u);
  EXPECT_EQ(d2.fixedObjects[0].index, 1u);
  EXPECT_TRUE(std::holds_alternative<Sphere>(d2.fixedObjects[0].object.shape));
}

TEST(ParserErrors, SeveralObjects) {
  const std::string two = withObjects(R"([[objects]]
shape = "sphere"
radius = 0.5
position = [5.0, 4.0, 3.0]
[[objects]]
shape = "sphere"
radius = 0.5
position = [9.0, 4.0, 3.0]
)");
  EXPECT_CONTAINS(errorOf(two, {"objects[1].radiuss=1.0"}), "unknown key objects[1].radiuss (did you mean objects[1].radius?)");
  EXPECT_CONTAINS(errorOf(two, {"objects[1].radius=-1.0"}), "objects[1].radius must be > 0");
  EXPECT_CONTAINS(errorOf(two, {"objects[1].tracked=1"}), "objects[1].tracked must be true or false (got integer)");
  EXPECT_CONTAINS(errorOf(two, {"objects[0].tracked=true", "objects[1].tracked=true"}),
                  "objects[1].tracked = true, but objects[0] is tracked already");
  EXPECT_CONTAINS(errorOf(two, {"objects[1].material=\"skin\""}), "objects[1].material names no [materials.skin] table");
  EXPECT_CONTAINS(errorOf(two, {"objects=[]"}), "objects must be an array of tables ([[objects]])");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + "[[objects]]\nshape = \"sphere\"\nradius = 1.0\nposition = [1.0, 1.0, 1.0]\n"),
                  "objects cannot be given together with [object]");
  std::string noPosition = two;
  noPosition.erase(noPosition.rfind("position = [9.0, 4.0, 3.0]\n"));
  EXPECT_CONTAINS(errorOf(noPosition), "bad.toml:18:1: objects[1].position is required (a fixed object stands at its position");
}

TEST(ParserErrors, TheBidirectionalEstimatorNamesWhatItCannotTrace) {
  // simulation.estimator: "emitter" (the default) or "bidirectional", which needs reciprocal
  // diffuse surfaces (lambert, phong, mixtures of them), no window and no fixed objects; a
  // refusal names the key where it was given.
  const std::string sim = "[simulation]\nmodel = \"raytrace\"\nestimator = \"bidirectional\"\n";
  const std::string lambert = "[material]\nmodel = \"lambert\"\nreflectance = 0.5\n";
  EXPECT_FALSE(parseSceneString(std::string(kBase) + lambert, "ok.toml").simulation.bidirectional);
  EXPECT_TRUE(parseSceneString(std::string(kBase) + lambert + sim, "ok.toml").simulation.bidirectional);
  EXPECT_TRUE(parseSceneString(std::string(kBase) + "[material]\nmodel = \"phong\"\nreflectance = 0.5\nexponent = 20.0\n" + sim, "ok.toml")
                  .simulation.bidirectional);
  EXPECT_CONTAINS(errorOf(std::string(kBase) + sim),
                  "bad.toml:20:13: simulation.estimator: bidirectional needs reciprocal diffuse surfaces (lambert, phong or "
                  "mixtures of them), no [cover] and no fixed [[objects]], but the object's material is mirror");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + lambert + sim + "[cover]\nelevation = 0.4\nthickness = 0.2\nindex = 1.5\n"),
                  "bad.toml:23:13: simulation.estimator: bidirectional needs reciprocal diffuse surfaces (lambert, phong or "
                  "mixtures of them), no [cover] and no fixed [[objects]], but the scene has a [cover] window");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + lambert, {"simulation.estimator=\"bidirectional\"", "board.size=[30.0, 30.0]",
                                                         "board.material={ model = \"mirror\" }"}),
                  "simulation.estimator: bidirectional needs reciprocal diffuse surfaces (lambert, phong or mixtures of them), no "
                  "[cover] and no fixed [[objects]], but the board's material is mirror");
  EXPECT_CONTAINS(errorOf(std::string(kBase) + lambert + "[simulation]\nestimator = \"light\"\n"),
                  "bad.toml:22:13: simulation.estimator must be emitter or bidirectional (got \"light\")");
}
