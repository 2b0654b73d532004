// The command line contract: exit codes, messages naming file/line/key, the measurement
// file format, 000's Table II through `glint simulate`, and nothing written on bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <csignal>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <set>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <cstring>
#include <sstream>

#include "cli_run.h"

namespace fs = std::filesystem;
using clitest::glint;
using clitest::Result;
using clitest::scratch;
using clitest::slurp;
using clitest::src;

namespace {


fs::path writeScene(const std::string& name, const std::string& text) {
  const fs::path p = scratch() / name;
  std::ofstream(p) << text;
  return p;
}

std::vector<std::vector<std::string>> readCsv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    rows.push_back(f);
  }
  return rows;
}

constexpr double kPiForTest = 3.14159265358979323846;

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

#define EXPECT_CONTAINS(hay, needle) EXPECT_NE(std::string(hay).find(needle), std::string::npos) << (hay)

}  // namespace

TEST(Cli, VersionHelpAndUsage) {
  const Result v = glint({"--version"});
  EXPECT_EQ(v.code, 0);
  EXPECT_CONTAINS(v.out, "glint 0.1.0");
  EXPECT_EQ(glint({"--help"}).code, 0);
  for (const char* cmd : {"check", "simulate", "mesh"}) {
    const Result h = glint({cmd, "--help"});
    EXPECT_EQ(h.code, 0) << cmd;
    EXPECT_CONTAINS(h.out, cmd);
  }
  EXPECT_EQ(glint({"frobnicate"}).code, 2);
  EXPECT_EQ(glint({"simulate"}).code, 2);
  EXPECT_EQ(glint({"simulate", src("scenes/mouse4.toml"), "--model", "magic"}).code, 2);
  const Result missing = glint({"check", "no/such/scene.toml"});
  EXPECT_EQ(missing.code, 2);
  EXPECT_CONTAINS(missing.err, "no/such/scene.toml: cannot open scene file");
}

// A scene's warning is printed once by every command that reads the scene.
TEST(Cli, SceneWarningsArePrintedOnce) {
  std::string text = slurp(src("scenes/mouse4.toml"));
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"[9.0, 5.0, 0.0]", "[9.0, 2.0, 0.0]"},
                                 {"[6.0, 10.0, 0.0]", "[6.0, 2.0, 0.0]"}, {"[2.0, 9.0, 0.0]", "[12.0, 2.0, 0.0]"}})
    text.replace(text.find(from), from.size(), to);
  const fs::path scene = writeScene("collinear.toml", text);
  const std::string warning = "all emitters and receivers lie on one line";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"check", scene.string()}, {"simulate", scene.string(), "--out", (scratch() / "collinear-sim").string()},
        {"gap", scene.string(), "--out", (scratch() / "collinear-gap").string(), "--methods", "ml"}}) {
    const Result r = glint(args);
    std::size_t count = 0;
    for (std::size_t at = r.err.find(warning); at != std::string::npos; at = r.err.find(warning, at + 1)) ++count;
    EXPECT_EQ(count, 1u) << args[0] << ":\n" << r.err;
  }
}

// `glint` alone and `glint help [CMD]` print the help; every --help ends with an example and
// the document to read; mistyped commands, subcommands and flags get the nearest name.
TEST(Cli, HelpExamplesAndDidYouMean) {
  const Result bare = glint({});
  EXPECT_EQ(bare.code, 0);
  EXPECT_CONTAINS(bare.out, "simulate");
  EXPECT_CONTAINS(bare.out, "Example:");
  const Result help = glint({"help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_EQ(help.out, bare.out);
  const Result hs = glint({"help", "simulate"});
  EXPECT_EQ(hs.code, 0);
  EXPECT_EQ(hs.out, glint({"simulate", "--help"}).out);
  EXPECT_CONTAINS(glint({"help", "paper", "fig8"}).out, "--exact");
  for (const std::vector<std::string>& c : std::vector<std::vector<std::string>>{
           {"check"}, {"simulate"}, {"mesh"}, {"localize"}, {"crlb"}, {"paper", "fig8"}, {"bench", "trace"}, {"gap"}, {"calibrate"},
           {"layout", "analyze"}, {"layout", "optimize"}, {"render"}, {"plot", "intensity"}, {"plot", "gap"}, {"report"}}) {
    std::vector<std::string> args = c;
    args.push_back("--help");
    const Result h = glint(args);
    EXPECT_EQ(h.code, 0) << c[0];
    EXPECT_CONTAINS(h.out, "Example:\n  glint " + c[0]);
    EXPECT_CONTAINS(h.out, "Read docs/");
  }
  const Result cmd = glint({"simulat", src("scenes/mouse4.toml")});
  EXPECT_EQ(cmd.code, 2);
  EXPECT_CONTAINS(cmd.err, "unknown command simulat (did you mean simulate?)");
  const Result sub = glint({"paper", "fig-8"});
  EXPECT_EQ(sub.code, 2);
  EXPECT_CONTAINS(sub.err, "glint paper: unknown command fig-8 (did you mean fig8?)");
  const Result flag = glint({"gap", src("scenes/mouse4.toml"), "--metods", "ml"});
  EXPECT_EQ(flag.code, 2);
  EXPECT_CONTAINS(flag.err, "unknown option --metods (did you mean --methods?)");
  const Result unknownHelp = glint({"help", "simulat"});
  EXPECT_EQ(unknownHelp.code, 2);
  EXPECT_CONTAINS(unknownHelp.err, "did you mean simulate?");
  const Result neg = glint({"gap", src("scenes/mouse4.toml"), "--threads", "-1"});
  EXPECT_EQ(neg.code, 2);
  EXPECT_CONTAINS(neg.err, "--threads");
}

// The same concept has the same flag in every command.
TEST(Cli, SharedFlagsHaveOneName) {
  auto has = [](const std::vector<std::string>& cmd, const std::string& flag) {
    std::vector<std::string> args = cmd;
    args.push_back("--help");
    const std::string out = glint(args).out;
    return out.find(flag + " ") != std::string::npos || out.find(flag + ",") != std::string::npos;
  };
  for (const auto& c : std::vector<std::vector<std::string>>{{"simulate"}, {"gap"}, {"calibrate"}, {"localize"}, {"render"},
                                                              {"report"}, {"plot", "intensity"}, {"bench", "trace"}, {"paper", "fig11"}})
    EXPECT_TRUE(has(c, "--threads")) << c[0];
  for (const auto& c : std::vector<std::vector<std::string>>{{"simulate"}, {"gap"}, {"calibrate"}, {"bench", "trace"}, {"paper", "fig11"}})
    EXPECT_TRUE(has(c, "--samples")) << c[0];
  for (const auto& c : std::vector<std::vector<std::string>>{{"simulate"}, {"gap"}, {"calibrate"}, {"report"}, {"layout", "optimize"}})
    EXPECT_TRUE(has(c, "--quiet")) << c[0];
  for (const auto& c : std::vector<std::vector<std::string>>{{"gap"}, {"localize"}, {"layout", "optimize"}})
    EXPECT_TRUE(has(c, "--methods")) << c[0];
  for (const auto& c : std::vector<std::vector<std::string>>{{"simulate"}, {"gap"}, {"calibrate"}, {"localize"}, {"crlb"}, {"mesh"},
                                                              {"render"}, {"report"}, {"plot", "gap"}, {"layout", "analyze"}})
    EXPECT_TRUE(has(c, "--out")) << c[0];
}

TEST(Cli, SimulateReproducesTableII) {
  // 000 Table II: with gain 1, P^(-1/2) is the range sum in metres: F1F2 0.092221 ...
  const fs::path out = scratch() / "table2";
  const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--model", "ideal-sum", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = readCsv(out / "measurements.csv");
  ASSERT_EQ(rows.size(), 1u + 16u);
  EXPECT_EQ(slurp(out / "measurements.csv").substr(0, 44), "position,x,y,z,emitter,receiver,power,stderr");
  std::map<std::pair<std::string, std::string>, double> w;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 8u);
    EXPECT_EQ(rows[i][0], "0");
    EXPECT_EQ(rows[i][1], "0.05");
    EXPECT_EQ(rows[i][2], "0.04");
    EXPECT_EQ(rows[i][3], "0.03");
    EXPECT_EQ(rows[i][7], "0");
    // 15 significant digits: d.dddddddddddddde+XX
    EXPECT_EQ(rows[i][6].size(), std::string("1.23456789012345e-02").size()) << rows[i][6];
    w[{rows[i][4], rows[i][5]}] = 1.0 / std::sqrt(std::stod(rows[i][6]));
  }
  const struct { const char *a, *b; double printed; } table2[] = {
      {"F1", "F2", 0.092221}, {"F1", "F3", 0.10905}, {"F1", "F4", 0.10681},
      {"F2", "F3", 0.11881},  {"F2", "F4", 0.11656}, {"F3", "F4", 0.13340}};
  for (const auto& t : table2) {
    for (auto key : {std::make_pair(std::string(t.a), std::string(t.b)), std::make_pair(std::string(t.b), std::string(t.a))}) {
      ASSERT_TRUE(w.count(key));
      // 5 significant digits
      const double scale = std::pow(10.0, std::floor(std::log10(t.printed)) - 4);
      EXPECT_NEAR(w[key], t.printed, 0.5 * scale) << key.first << key.second;
    }
  }
  // Self pairs: the range sum is twice the distance to the sensor: F1 is sqrt(17) cm away.
  const double self11 = w[{"F1", "F1"}];
  EXPECT_NEAR(self11, 2 * std::sqrt(17.0) / 100, 1e-14);
  // Row order: emitters outer, receivers inner, both in scene order.
  EXPECT_EQ(rows[2][4] + rows[2][5], "F1F2");
  EXPECT_EQ(rows[5][4] + rows[5][5], "F2F1");
  const auto meta = nlohmann::json::parse(slurp(out / "meta.json"));
  EXPECT_EQ(meta["model"], "ideal-sum");
  EXPECT_EQ(meta["seed"], 1);
  EXPECT_EQ(meta["scene_sha256"].get<std::string>().size(), 64u);
  EXPECT_TRUE(meta.contains("glint_version"));
  EXPECT_TRUE(meta.contains("date"));
  EXPECT_TRUE(meta.contains("scene"));
}

TEST(Cli, ProductModelAndGain) {
  const fs::path out = scratch() / "product";
  const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--model", "ideal-product", "--set", "simulation.gain=2.5",
                       "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = readCsv(out / "measurements.csv");
  // F1F2: |p-e| = sqrt(17) cm, |p-r| = sqrt(26) cm.
  const double want = 2.5 / (17e-4 * 26e-4);
  EXPECT_NEAR(std::stod(rows[2][6]) / want - 1, 0.0, 1e-13);
}

TEST(Cli, SetOverridesAndGridSweep) {
  const fs::path out = scratch() / "grid";
  const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--set",
                       "positions.grid={ min = [1.0, 1.0, 1.0], max = [3.0, 2.0, 4.0], steps = [3, 2, 2] }", "--set",
                       "object.radius=0.3", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = readCsv(out / "measurements.csv");
  ASSERT_EQ(rows.size(), 1u + 12u * 16u);
  // Position 1 is the second x step; position 3 the second y row; 6 the second z layer.
  EXPECT_EQ(rows[1 + 16 * 1][1], "0.02");
  EXPECT_EQ(rows[1 + 16 * 3][2], "0.02");
  EXPECT_EQ(rows[1 + 16 * 6][3], "0.04");
  EXPECT_EQ(rows[1 + 16 * 11][0], "11");
  const Result p = glint({"simulate", src("scenes/mouse4.toml"), "--set", "object.position=[7.0,8.0,4.0]", "--out",
                       (scratch() / "moved").string()});
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_EQ(readCsv(scratch() / "moved" / "measurements.csv")[1][1], "0.07");
}

TEST(Cli, CheckSummary) {
  const Result r = glint({"check", src("scenes/mouse4.toml")});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "sensors: 4");
  EXPECT_CONTAINS(r.out, "object: sphere radius 0.005 m");
  EXPECT_CONTAINS(r.out, "triangles: 5120");
  EXPECT_CONTAINS(r.out, "bounding box at position 0: min (0.045, 0.035, 0.025) m, max (0.055, 0.045, 0.035) m");
  EXPECT_CONTAINS(r.out, "positions: 1");
  EXPECT_EQ(r.out.find("disc radius"), std::string::npos);  // the defaults are not repeated
  // The values a user set beside the defaults: the emitting disc, the receiver's cutoff and responsivity.
  const Result s = glint({"check", src("scenes/mouse4.toml"), "--set", "emitter.radius=0.1", "--set", "receiver.cutoff_deg=60.0", "--set",
                          "receiver.responsivity=0.6"});
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_CONTAINS(s.out, "cutoff 90 deg, disc radius 0.001 m)");
  EXPECT_CONTAINS(s.out, "(A 1e-06 m2, n 1, cutoff 60 deg, 0.6 A/W)");
  // The sensor column is as wide as the longest name, counted in characters (UTF-8 "Ä1" is 3
  // bytes): every emitter column starts at one character offset.
  const Result u = glint({"check", src("scenes/mouse4.toml"), "--set", "sensors[0].name=\"Ä1\"", "--set",
                          "sensors[1].name=\"photodiode-2\""});
  ASSERT_EQ(u.code, 0) << u.err;
  std::vector<std::size_t> at;
  std::stringstream lines(u.out);
  for (std::string l; std::getline(lines, l);)
    if (const std::size_t e = l.find(" emitter ("); e != std::string::npos)
      at.push_back(std::size_t(std::count_if(l.begin(), l.begin() + std::ptrdiff_t(e), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; })));
  ASSERT_EQ(at.size(), 4u) << u.out;
  for (const std::size_t a : at) EXPECT_EQ(a, at[0]) << u.out;
  EXPECT_EQ(at[0], 2 + std::string("photodiode-2").size()) << u.out;
}

TEST(Cli, ShippedScenesLoadAndSimulate) {
  for (const char* s : {"mouse4.toml", "sphere.toml", "trapezoidal-icositetrahedron.toml",
                        "pentagonal-icositetrahedron.toml", "hand-left.toml", "reference.toml", "mouse4-lambert.toml",
                        "mouse4-measured.toml", "hand-poses.toml"}) {
    const Result c = glint({"check", src(std::string("scenes/") + s)});
    EXPECT_EQ(c.code, 0) << s << "\n" << c.err;
    const fs::path out = scratch() / (std::string("shipped_") + s);
    const Result r = glint({"simulate", src(std::string("scenes/") + s), "--out", out.string()});
    EXPECT_EQ(r.code, 0) << s << "\n" << r.err;
    EXPECT_TRUE(fs::exists(out / "measurements.csv")) << s;
  }
  const Result h = glint({"check", src("scenes/hand-left.toml")});
  EXPECT_CONTAINS(h.out, "triangles: 2314");
}

TEST(Cli, RaytraceThreadsGiveIdenticalBytes) {
  // The random stream is a pure function of (seed, position, emitter): 1 and 2 threads agree.
  for (const char* material : {"lambert", "mirror"}) {
    std::string outs[2];
    for (int t = 1; t <= 2; ++t) {
      const fs::path out = scratch() / (std::string("rt_") + material + std::to_string(t));
      const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--model", "raytrace", "--threads", std::to_string(t),
                              "--set", std::string("material.model=\"") + material + "\"", "--set", "simulation.samples=2000",
                              "--set", "emitter.radius=0.05", "--out", out.string()});
      ASSERT_EQ(r.code, 0) << r.err;
      outs[t - 1] = slurp(out / "measurements.csv");
    }
    EXPECT_EQ(outs[0], outs[1]) << material;
    EXPECT_NE(outs[0].find(",F1,F2,"), std::string::npos);
  }
}

TEST(Cli, MeshExportEveryShape) {
  for (const char* shape : {"sphere", "disc", "trapezoidal-icositetrahedron", "pentagonal-icositetrahedron", "hand:left",
                            "hand:right"})
    for (const char* ext : {"obj", "stl", "ply"}) {
      std::string name = std::string(shape) + "." + ext;
      std::replace(name.begin(), name.end(), ':', '_');
      const fs::path out = scratch() / name;
      const Result r = glint({"mesh", shape, "--out", out.string()});
      EXPECT_EQ(r.code, 0) << shape << " " << ext << ": " << r.err;
      EXPECT_GT(fs::file_size(out), 100u);
      // Converting the file back through assimp keeps the triangle count.
      const Result back = glint({"mesh", out.string(), "--out", (scratch() / ("back_" + name + ".obj")).string()});
      EXPECT_EQ(back.code, 0) << back.err;
      const auto tri = [](const std::string& s) { return s.substr(s.find("vertices, ") + 10, s.find(" triangles") - s.find("vertices, ") - 10); };
      EXPECT_EQ(tri(back.out), tri(r.out)) << name;
    }
  const Result h = glint({"mesh", "hand:left", "--out", (scratch() / "hand.obj").string()});
  EXPECT_CONTAINS(h.out, "2314 triangles");
  const Result bad = glint({"mesh", "sphere", "--out", (scratch() / "sphere.xyz").string()});
  EXPECT_EQ(bad.code, 2);
  EXPECT_CONTAINS(bad.err, "unknown mesh format");
  EXPECT_EQ(glint({"mesh", "cube", "--out", (scratch() / "c.obj").string()}).code, 2);
}

// One case per input error of the scene contract: the exit code is 2, the message names
// the file, line, column and key, and `simulate` writes nothing.
struct BadCase {
  const char* name;
  std::string text;
  std::vector<std::string> extra;  // extra CLI arguments (--set ...)
  std::string message;
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class CliBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(CliBadInput, ExitCodeAndMessage) {
  const BadCase& c = GetParam();
  const fs::path scene = writeScene(std::string(c.name) + ".toml", c.text);
  std::string msg = c.message;
  const std::string token = "FILE";
  if (auto pos = msg.find(token); pos != std::string::npos) msg.replace(pos, token.size(), scene.string());
  std::vector<std::string> args = {"check", scene.string()};
  args.insert(args.end(), c.extra.begin(), c.extra.end());
  const Result chk = glint(args);
  EXPECT_EQ(chk.code, 2) << chk.err;
  EXPECT_CONTAINS(chk.err, msg);
  const fs::path out = scratch() / (std::string("bad_") + c.name);
  args = {"simulate", scene.string(), "--out", out.string()};
  args.insert(args.end(), c.extra.begin(), c.extra.end());
  const Result sim = glint(args);
  EXPECT_EQ(sim.code, 2) << sim.err;
  EXPECT_CONTAINS(sim.err, msg);
  EXPECT_FALSE(fs::exists(out / "measurements.csv"));
  EXPECT_FALSE(fs::exists(out / "meta.json"));
}

std::string with(const std::string& from, const std::string& to) {
  std::string t = kBase;
  t.replace(t.find(from), from.size(), to);
  return t;
}

INSTANTIATE_TEST_SUITE_P(
    Catalogue, CliBadInput,
    ::testing::Values(
        BadCase{"syntax", "units = \"cm\"\n[object\n", {}, "FILE:2:"},
        BadCase{"unknown_key", with("radius = 0.5", "radius = 0.5\nradiuss = 1"), {},
                "FILE:17:1: unknown key object.radiuss (did you mean object.radius?)"},
        BadCase{"range", with("radius = 0.5", "radius = -1"), {}, "FILE:16:10: object.radius must be > 0 (got -1)"},
        BadCase{"wrong_type", with("radius = 0.5", "radius = [1]"), {}, "FILE:16:10: object.radius must be a number (got array)"},
        BadCase{"missing_key", with("shape = \"sphere\"\n", ""), {}, "FILE:14:1: object.shape is required"},
        BadCase{"missing_object", std::string(kBase).substr(0, std::string(kBase).find("[object]")), {}, "object is required"},
        BadCase{"zero_normal", with("position = [6.0, 10.0, 0.0]", "position = [6.0, 10.0, 0.0]\nnormal = [0.0, 0.0, 0.0]"),
                {}, "FILE:11:10: sensors[2].normal must not be the zero vector"},
        BadCase{"duplicate_name", with("name = \"F4\"", "name = \"F2\""), {},
                "FILE:12:8: sensors[3].name duplicates the name of sensors[1] (\"F2\")"},
        BadCase{"two_sensors", std::string(kBase).substr(std::string(kBase).find("[[sensors]]\nname = \"F3\"")), {},
                "at least three sensors are needed (got 2)"},
        BadCase{"empty_grid",
                std::string(kBase) + "[positions]\ngrid = { min = [0.0, 0.0, 1.0], max = [1.0, 1.0, 2.0], steps = [0, 1, 1] }\n",
                {}, "positions.grid.steps[0] must be >= 1: the grid is empty (got 0)"},
        BadCase{"exponent_and_half_angle", std::string(kBase) + "[emitter]\nhalf_angle_deg = 30.0\nexponent = 2.0\n", {},
                "FILE:19:18: emitter.half_angle_deg cannot be given together with emitter.exponent"},
        BadCase{"sensor_exponent_and_half_angle",
                with("name = \"F1\"", "name = \"F1\"\nreceiver = { area = -0.5 }"), {},
                "FILE:4:21: sensors[0].receiver.area must be > 0 (got -0.5)"},
        BadCase{"bad_unit", "units = \"inch\"\n" + std::string(kBase).substr(13), {},
                "FILE:1:9: units must be \"m\", \"cm\" or \"mm\" (got \"inch\")"},
        BadCase{"missing_mesh", with("shape = \"sphere\"", "shape = \"mesh\"\nmesh = \"missing.obj\""), {},
                "FILE:16:8: object.mesh cannot open mesh file"},
        BadCase{"set_range", kBase, {"--set", "object.radius=-1"}, "--set object.radius=-1: object.radius must be > 0 (got -1)"},
        BadCase{"set_unknown", kBase, {"--set", "object.colour=\"red\""}, "--set object.colour=\"red\": unknown key object.colour"},
        BadCase{"set_syntax", kBase, {"--set", "object.position=[1,2"}, "--set object.position=[1,2: the value is not a TOML value"},
        BadCase{"sensor_on_sweep", with("position = [5.0, 4.0, 3.0]", "position = [3.0, 2.0, 0.0]"), {},
                "coincides with a sensor"}),
    [](const ::testing::TestParamInfo<BadCase>& i) { return std::string(i.param.name); });

TEST(Cli, BadMeshFileFailsCleanly) {
  std::ofstream(scratch() / "garbage.obj") << "not a mesh at all\n";
  const fs::path scene = writeScene("garbage_mesh.toml", with("shape = \"sphere\"", "shape = \"mesh\"\nmesh = \"garbage.obj\""));
  const Result r = glint({"check", scene.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_CONTAINS(r.err, scene.string() + ":16:8: object.mesh: ");
}

TEST(Cli, WarningsKeepExitCodeZero) {
  // Sensors not all in one plane: a warning naming the file, not an error.
  const fs::path scene = writeScene("nonplanar.toml", with("position = [2.0, 9.0, 0.0]", "position = [2.0, 9.0, 0.4]"));
  const Result r = glint({"check", scene.string()});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "warning: " + scene.string() + ": sensors: emitters and receivers are not all in one plane");
  // Degenerate triangles are dropped with a count.
  std::ofstream(scratch() / "degenerate.obj") << "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n";
  const fs::path s2 = writeScene("degenerate_mesh.toml", with("shape = \"sphere\"", "shape = \"mesh\"\nmesh = \"degenerate.obj\"\nmesh_units = \"cm\""));
  const Result d = glint({"check", s2.string()});
  EXPECT_EQ(d.code, 0) << d.err;
  EXPECT_CONTAINS(d.err, s2.string() + ":16:8: object.mesh: dropped 1 degenerate (zero-area) triangles");
  EXPECT_CONTAINS(d.out, "triangles: 1");
}

TEST(Cli, EmptyAndNonFiniteMeshesAreInputErrors) {
  std::ofstream(scratch() / "empty.obj") << "# no faces\nv 0 0 0\n";
  std::ofstream(scratch() / "inf.obj") << "v 0 0 0\nv 1 0 0\nv 1e999 1 0\nf 1 2 3\n";
  for (const char* mesh : {"empty.obj", "inf.obj"}) {
    const fs::path s = writeScene(std::string("mesh_") + mesh + ".toml",
                                  with("shape = \"sphere\"", std::string("shape = \"mesh\"\nmesh = \"") + mesh + "\""));
    const fs::path out = scratch() / (std::string("out_") + mesh);
    const Result r = glint({"simulate", s.string(), "--out", out.string()});
    EXPECT_EQ(r.code, 2) << mesh;
    EXPECT_CONTAINS(r.err, s.string() + ":16:8: object.mesh: ");
    EXPECT_FALSE(fs::exists(out / "measurements.csv"));
  }
}

TEST(CliLocalize, RecoversTheTruthFromIdealMeasurements) {
  // simulate a grid, then localize it: every method lands on the truth; estimates.csv's
  // header and layout are the contract of docs/localizers.md.
  const fs::path out = scratch() / "loc";
  const Result s = glint({"simulate", src("scenes/mouse4.toml"), "--set", "simulation.gain=0.37", "--set",
                          "positions.grid={ min = [2.0, 2.0, 1.5], max = [8.0, 8.0, 6.0], steps = [3, 3, 2] }", "--out",
                          out.string()});
  ASSERT_EQ(s.code, 0) << s.err;
  const Result l = glint({"localize", src("scenes/mouse4.toml"), "--measurements", (out / "measurements.csv").string()});
  ASSERT_EQ(l.code, 0) << l.err;
  const auto rows = readCsv(out / "estimates.csv");
  EXPECT_EQ(slurp(out / "estimates.csv").substr(0, 71),
            "position,method,status,x,y,z,scale,residual,true_x,true_y,true_z,error\n");
  ASSERT_EQ(rows.size(), 1u + 18u * 6u);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 12u) << i;
    EXPECT_EQ(rows[i][2], "ok") << rows[i][1] << " position " << rows[i][0];
    EXPECT_LT(std::stod(rows[i][11]), 1e-6 * 0.11) << rows[i][1];
    EXPECT_NEAR(std::stod(rows[i][6]), 0.37, 1e-6) << rows[i][1];
  }
  // Known gain, one method, explicit output.
  const Result k = glint({"localize", src("scenes/mouse4.toml"), "--measurements", (out / "measurements.csv").string(),
                          "--method", "spheroid,ml", "--gain", "0.37", "--out", (scratch() / "est2.csv").string()});
  ASSERT_EQ(k.code, 0) << k.err;
  EXPECT_EQ(readCsv(scratch() / "est2.csv").size(), 1u + 18u * 2u);
}

TEST(CliLocalize, BadMeasurementFilesExit2AndWriteNothing) {
  const fs::path dir = scratch() / "badmeas";
  fs::create_directories(dir);
  const std::string header = "position,x,y,z,emitter,receiver,power,stderr\n";
  const struct { const char* name; std::string text; std::string msg; } cases[] = {
      {"header.csv", "position,x,y,z,emitter,power,stderr\n", "header.csv:1: wrong header: no column \"receiver\""},
      {"sensor.csv", header + "0,0.05,0.04,0.03,F1,F9,1.0,0\n", "sensor.csv:2: receiver \"F9\" is not a sensor"},
      {"number.csv", header + "0,0.05,0.04,0.03,F1,F2,one,0\n", "number.csv:2: power \"one\" is not a number"},
      {"short.csv", header + "0,0.05,0.04,0.03,F1,F2\n", "short.csv:2: short row"},
      {"dup.csv", header + "0,0.05,0.04,0.03,F1,F2,1,0\n0,0.05,0.04,0.03,F1,F2,1,0\n", "dup.csv:3: duplicate row"}};
  for (const auto& c : cases) {
    std::ofstream(dir / c.name) << c.text;
    const fs::path est = dir / (std::string(c.name) + ".est.csv");
    const Result r = glint({"localize", src("scenes/mouse4.toml"), "--measurements", (dir / c.name).string(), "--out", est.string()});
    EXPECT_EQ(r.code, 2) << c.name;
    EXPECT_CONTAINS(r.err, c.msg);
    EXPECT_FALSE(fs::exists(est)) << c.name;
  }
  // Bad powers are reported with their row and left out: insufficient, not an error.
  std::ofstream(dir / "nan.csv") << header << "0,0.05,0.04,0.03,F1,F1,nan,0\n0,0.05,0.04,0.03,F1,F2,-1,0\n";
  const Result r = glint({"localize", src("scenes/mouse4.toml"), "--measurements", (dir / "nan.csv").string(), "--out",
                          (dir / "nan.est.csv").string()});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "nan.csv:2: left out");
  EXPECT_CONTAINS(r.err, "nan.csv:3: left out");
  const auto rows = readCsv(dir / "nan.est.csv");
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(rows[i][2], "insufficient");
  // A mostly dark sweep: the first 20 rows left out are named, the rest counted in one line.
  {
    std::ofstream dark(dir / "dark.csv");
    dark << header;
    const char* names[] = {"F1", "F2", "F3", "F4"};
    for (int p = 0; p < 3; ++p)
      for (int e = 0; e < 4; ++e)
        for (int q = 0; q < 4; ++q) dark << p << ",0.05,0.04,0.03," << names[e] << "," << names[q] << ",0,0\n";
  }
  const Result dk = glint({"localize", src("scenes/mouse4.toml"), "--measurements", (dir / "dark.csv").string(), "--out",
                           (dir / "dark.est.csv").string()});
  EXPECT_EQ(dk.code, 0) << dk.err;
  EXPECT_CONTAINS(dk.err, "dark.csv:21: left out: power = 0");
  EXPECT_EQ(dk.err.find("dark.csv:22: left out"), std::string::npos) << dk.err;
  EXPECT_CONTAINS(dk.err, "dark.csv: 28 more readings left out (the first 20 are named above)");
  // Why no method has an estimate: one note per method and reason, with the positions.
  EXPECT_CONTAINS(dk.err, "note: hanebeck: 3 of 3 estimates insufficient (positions 0, 1, 2): an unknown gain needs usable readings of "
                          "four or more emitters (0 have any)");
  EXPECT_CONTAINS(dk.err, "note: ml: 3 of 3 estimates insufficient (positions 0, 1, 2): too few usable pairs for ml");
  EXPECT_EQ(glint({"localize", src("scenes/mouse4.toml"), "--measurements", (dir / "nan.csv").string(), "--method", "magic"}).code, 2);
  EXPECT_EQ(glint({"localize", src("scenes/mouse4.toml"), "--measurements", (dir / "nan.csv").string(), "--gain", "-3"}).code, 2);
}

TEST(CliCrlb, WritesTheBound) {
  const fs::path out = scratch() / "crlb.csv";
  const Result r = glint({"crlb", src("scenes/mouse4.toml"), "--noise", "rel=0.01", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = readCsv(out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].size(), 13u);  // ... sqrt_trace, gdop, note
  EXPECT_EQ(rows[0][12], "note");
  EXPECT_GT(std::stod(rows[1][10]), 0.0);
  const Result k = glint({"crlb", src("scenes/mouse4.toml"), "--noise", "rel=0.01", "--gain", "known", "--out",
                          (scratch() / "crlb_known.csv").string()});
  ASSERT_EQ(k.code, 0);
  EXPECT_LT(std::stod(readCsv(scratch() / "crlb_known.csv")[1][10]), std::stod(rows[1][10]));
  EXPECT_EQ(glint({"crlb", src("scenes/mouse4.toml"), "--noise", "loud"}).code, 2);
}

TEST(CliPaper, TableIFig5Fig8) {
  const Result t = glint({"paper", "table1"});
  ASSERT_EQ(t.code, 0);
  EXPECT_CONTAINS(t.out, "F2F3F4 d2: computed 1.04348, printed 0.75  <-- differs from the print");
  EXPECT_CONTAINS(t.out, "1 value(s) differ from the print.");
  const Result f = glint({"paper", "fig5"});
  ASSERT_EQ(f.code, 0);
  EXPECT_CONTAINS(f.out, "F5' = F5 in the restricted frame = (1.517, -0.6897, 1.768)");
  EXPECT_CONTAINS(f.out, "w2 +0.0: r in [0.236; 0.854]");
  EXPECT_CONTAINS(f.out, "w1 -1.5: r in [0.233; 2.140]");
  EXPECT_CONTAINS(f.out, "w1 +1.2: r in [0.242; 0.560]");
  const fs::path out = scratch() / "fig8";
  const Result e = glint({"paper", "fig8", "--out", out.string()});
  ASSERT_EQ(e.code, 0) << e.err;
  // The grid count is the paper's exactly (on its printed measurement).
  EXPECT_CONTAINS(e.out, "311405 admissible (printed 311,405)");
  const auto pos = e.out.find("per component (seed 1): ");
  ASSERT_NE(pos, std::string::npos);
  const long normal = std::stol(e.out.substr(pos + 24));
  // Binomial standard deviation of the count is about 660: the paper's 832,509 within 4 sigma.
  EXPECT_NEAR(static_cast<double>(normal), 832509.0, 4 * 660.0);
  for (const char* name : {"fig8_grid.npy", "fig8_normal.npy", "fig8.json"}) EXPECT_TRUE(fs::exists(out / name)) << name;
  const std::string npy = slurp(out / "fig8_grid.npy");
  EXPECT_EQ(npy.substr(1, 5), "NUMPY");
  EXPECT_EQ(npy.size() % 8, 0u);
  EXPECT_EQ(npy.size(), 128u + 100u * 100u * 8u);
}

TEST(CliPaper, Hanebeck) {
  const Result r = glint({"paper", "hanebeck", "--trials", "1000"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "unweighted RMS");
  // Four rows k = 0.5, 2, 10, 50: weighted RMS below unweighted in each.
  std::stringstream ss(r.out);
  int rows = 0;
  for (std::string line; std::getline(ss, line);) {
    double k, u, w;
    if (std::sscanf(line.c_str(), "%lf %lf %lf", &k, &u, &w) == 3) {
      ++rows;
      EXPECT_LT(w, u) << line;
    }
  }
  EXPECT_EQ(rows, 4);
}

TEST(CliLocalize, TheFitIsTestedOnTheColumnTheStderrDescribes) {
  // Ray-traced Lambert readings under the sum model: ml misfits its power column's standard
  // errors (a warning); the stderr column is not the error of the measured column ([noise]),
  // so that column gets no goodness-of-fit warning unless --noise gives the sigmas.
  const fs::path dir = scratch() / "fit_test";
  const Result sim = glint({"simulate", src("scenes/mouse4-lambert.toml"), "--set", "simulation.model=\"raytrace\"", "--set",
                            "simulation.samples=2000", "--out", dir.string()});
  ASSERT_EQ(sim.code, 0) << sim.err;
  const std::string csv = (dir / "measurements.csv").string(), misfit = "estimates fit their readings worse than the standard errors allow";
  const Result power = glint({"localize", src("scenes/mouse4-lambert.toml"), "--measurements", csv, "--methods", "ml"});
  ASSERT_EQ(power.code, 0) << power.err;
  EXPECT_CONTAINS(power.err, "warning: ml: 1 of its 1 " + misfit);
  const Result measured = glint({"localize", src("scenes/mouse4-lambert.toml"), "--measurements", csv, "--methods", "ml", "--column", "measured"});
  ASSERT_EQ(measured.code, 0) << measured.err;
  EXPECT_EQ(measured.err.find(misfit), std::string::npos) << measured.err;
  EXPECT_CONTAINS(measured.err, "note: the measured column is weighted by the stderr column, the power's Monte Carlo error; "
                                "--noise scene weighs each reading by the scene's [noise]");
  const Result noise = glint({"localize", src("scenes/mouse4-lambert.toml"), "--measurements", csv, "--methods", "ml", "--column", "measured",
                              "--noise", "rel=1e-6"});
  ASSERT_EQ(noise.code, 0) << noise.err;
  EXPECT_CONTAINS(noise.err, misfit);
  // The scene's own [noise] gives the measured column its sigmas: the sum law misfits the
  // Lambert readings by far more than that noise allows.
  const Result scene = glint({"localize", src("scenes/mouse4-lambert.toml"), "--measurements", csv, "--methods", "ml", "--column", "measured",
                              "--noise", "scene", "--out", (dir / "scene.csv").string()});
  ASSERT_EQ(scene.code, 0) << scene.err;
  EXPECT_CONTAINS(scene.err, misfit);
  // A scene without [noise] has no noise to weigh by: an input error, nothing written.
  const Result none = glint({"localize", src("scenes/mouse4.toml"), "--measurements", csv, "--methods", "ml", "--noise", "scene",
                             "--out", (dir / "none.csv").string()});
  EXPECT_EQ(none.code, 2) << none.err;
  EXPECT_CONTAINS(none.err, "--noise scene: ");
  EXPECT_CONTAINS(none.err, "mouse4.toml has no [noise] table");
  EXPECT_FALSE(fs::exists(dir / "none.csv"));
  const Result bad = glint({"localize", src("scenes/mouse4-lambert.toml"), "--measurements", csv, "--noise", "shot"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_CONTAINS(bad.err, "--noise shot: expected rel=NUMBER, abs=NUMBER or scene");
}

TEST(CliLocalize, Ellipsoids) {
  const fs::path out = scratch() / "ell";
  ASSERT_EQ(glint({"simulate", src("scenes/mouse4.toml"), "--out", out.string()}).code, 0);
  const Result r = glint({"localize", src("scenes/mouse4.toml"), "--measurements", (out / "measurements.csv").string(),
                          "--method", "hanebeck", "--noise", "rel=0.01", "--ellipsoids", (out / "ellipsoids.csv").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = readCsv(out / "ellipsoids.csv");
  ASSERT_EQ(rows.size(), 2u);
  ASSERT_EQ(rows[0].size(), 13u);
  EXPECT_EQ(rows[0][12], "hypothesis");
  EXPECT_EQ(rows[1][12], "point");
  EXPECT_NEAR(std::stod(rows[1][10]), 1.0, 1e-6);
  EXPECT_GT(std::stod(rows[1][4]), 0.0);
}

TEST(CliNoise, MeasuredColumnAndLocalizeOnIt) {
  const fs::path out = scratch() / "noise";
  const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--set", "noise={ integration_time_s = 1e-3, read_noise_e = 10 }",
                          "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = readCsv(out / "measurements.csv");
  ASSERT_EQ(rows[0].size(), 9u);
  EXPECT_EQ(rows[0][8], "measured");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double p = std::stod(rows[i][6]), m = std::stod(rows[i][8]);
    EXPECT_NE(p, m);
    EXPECT_NEAR(m / p, 1.0, 1e-3);  // ~1e11 electrons: shot noise is tiny
  }
  const Result l = glint({"localize", src("scenes/mouse4.toml"), "--measurements", (out / "measurements.csv").string(),
                          "--column", "measured", "--method", "ml"});
  ASSERT_EQ(l.code, 0) << l.err;
  const auto est = readCsv(out / "estimates.csv");
  EXPECT_EQ(est[1][2], "ok");
  EXPECT_LT(std::stod(est[1][11]), 1e-3);
  // Bad [noise] values name the key.
  const Result b = glint({"check", src("scenes/mouse4.toml"), "--set", "noise={ adc_bits = 12 }"});
  EXPECT_EQ(b.code, 2);
  EXPECT_CONTAINS(b.err, "noise.adc_full_scale_W is required");
}

TEST(CliRaytrace, TargetRelativeErrorIsReached) {
  const fs::path out = scratch() / "target";
  const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--model", "raytrace", "--set", "material.model=\"lambert\"",
                          "--set", "simulation.samples=2000000", "--target-rel-error", "0.01", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = readCsv(out / "measurements.csv");
  double worst = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) worst = std::max(worst, std::stod(rows[i][7]) / std::stod(rows[i][6]));
  std::cout << "worst relative standard error " << worst << "\n";
  EXPECT_LE(worst, 0.01);
  EXPECT_GT(worst, 0.0);  // Monte Carlo pairs; where it stops: Transport.RelativeErrorTargetStopsAfterTheFirstBatchesThatReachIt
  const auto meta = nlohmann::json::parse(slurp(out / "meta.json"));
  EXPECT_EQ(meta["target_rel_error_missed"]["rows"], 0);
  EXPECT_TRUE(meta["target_rel_error_missed"]["worst"].is_null());
  EXPECT_EQ(r.err.find("target-rel-error"), std::string::npos) << r.err;
  // The samples the target took: one run per emitter, each stopped well below the budget.
  const auto& used = meta["samples_used"];
  EXPECT_EQ(used["runs"], 4);
  EXPECT_GE(used["min"].get<std::int64_t>(), 1);
  EXPECT_LE(used["min"].get<std::int64_t>(), used["max"].get<std::int64_t>());
  EXPECT_LT(used["max"].get<std::int64_t>(), 2000000);
  EXPECT_LE(used["total"].get<std::int64_t>(), 4 * used["max"].get<std::int64_t>());
  EXPECT_GE(used["total"].get<std::int64_t>(), 4 * used["min"].get<std::int64_t>());
}

TEST(CliRaytrace, ATargetTheSamplesDoNotReachIsReported) {
  // 20000 samples per emitter cannot bring every Lambert pair to 0.1 %: the rows that stay above
  // it are counted in meta.json, with the worst, and a warning says so (the run is still exit 0:
  // the rows hold honest standard errors).
  const fs::path out = scratch() / "target_missed";
  const Result r = glint({"simulate", src("scenes/mouse4-lambert.toml"), "--target-rel-error", "0.001", "--quiet", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = readCsv(out / "measurements.csv");
  std::size_t above = 0, worstRow = 0;
  double worst = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double rel = std::stod(rows[i][7]) / std::stod(rows[i][6]);
    above += rel > 0.001;
    if (rel > worst) worst = rel, worstRow = i;
  }
  ASSERT_GT(above, 0u) << "the samples reached the target: the test needs a harder one";
  const auto miss = nlohmann::json::parse(slurp(out / "meta.json"))["target_rel_error_missed"];
  EXPECT_EQ(miss["rows"], above);
  EXPECT_EQ(miss["worst"]["position"], std::stoi(rows[worstRow][0]));
  EXPECT_EQ(miss["worst"]["emitter"], rows[worstRow][4]);
  EXPECT_EQ(miss["worst"]["receiver"], rows[worstRow][5]);
  EXPECT_NEAR(miss["worst"]["rel_error"].get<double>(), worst, 1e-12 * worst);  // the CSV holds 15 digits
  EXPECT_CONTAINS(r.err, "warning: simulate: " + std::to_string(above) + " of 16 rows are above --target-rel-error 0.001");
  EXPECT_CONTAINS(r.err, "(simulation.samples = 20000 per emitter)");
  // Without a target there is nothing to miss.
  const fs::path plain = scratch() / "target_none";
  ASSERT_EQ(glint({"simulate", src("scenes/mouse4-lambert.toml"), "--quiet", "--out", plain.string()}).code, 0);
  EXPECT_FALSE(nlohmann::json::parse(slurp(plain / "meta.json")).contains("target_rel_error_missed"));
}

TEST(CliBench, TracePrintsTheLines) {
  // The lone sphere: one query per path, its primary ray, met in double precision without
  // Embree and replayed on Embree's own sphere primitive (4 emitters x 2000 samples).
  const Result alone = glint({"bench", "trace", src("scenes/mouse4.toml"), "--set", "material.model=\"lambert\"", "--samples", "2000"});
  ASSERT_EQ(alone.code, 0) << alone.err;
  EXPECT_CONTAINS(alone.out, "\nreplay_queries 8000\n");
  EXPECT_CONTAINS(alone.out, "\nreplay_occlusion_queries 0\n");
  EXPECT_CONTAINS(alone.out, "\nqueries_per_path 1\n");
  EXPECT_CONTAINS(alone.out, "\ntrace_ns_per_path ");
  const auto lastAlone = alone.out.substr(alone.out.rfind('\n', alone.out.size() - 2) + 1);
  ASSERT_EQ(lastAlone.rfind("efficiency ", 0), 0u) << lastAlone;
  EXPECT_GT(std::stod(lastAlone.substr(11)), 0.0);
  // With a board (every segment an Embree query).
  const Result r = glint({"bench", "trace", src("scenes/mouse4.toml"), "--set", "material.model=\"lambert\"", "--set",
                          "board={ size = [30.0, 30.0], material = { model = \"lambert\", reflectance = 0.1 } }", "--samples", "20000"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* key : {"trace_rays_per_s ", "raw_rays_per_s ", "thread_scaling ", "efficiency ", "replay_queries ",
                          "time_to_1pct_median_self_pairs_s ", "time_to_1pct_worst_pair_s "})
    EXPECT_CONTAINS(r.out, key);
  // efficiency comes last: the bare replay of the position's own queries over glint's trace of it.
  const auto last = r.out.substr(r.out.rfind('\n', r.out.size() - 2) + 1);
  EXPECT_EQ(last.rfind("efficiency ", 0), 0u) << last;
  const double efficiency = std::stod(last.substr(11));
  EXPECT_GT(efficiency, 0.0);
  EXPECT_CONTAINS(r.out, "replay_mismatches 0\n");  // the replay makes the very queries of the trace
  // The replay holds every query: at least one intersection per emitted sample (4 emitters x 20000).
  const auto at = r.out.find("replay_queries ");
  const long long queries = std::stoll(r.out.substr(at + 15));
  EXPECT_GE(queries, 80000);
  // queries_per_path: the replay's queries over the position's paths (4 emitters x 20000).
  EXPECT_CONTAINS(r.out, "replay_paths 80000\n");
  const auto qp = r.out.find("queries_per_path ");
  ASSERT_NE(qp, std::string::npos);
  EXPECT_NEAR(std::stod(r.out.substr(qp + 17)), double(queries) / 80000.0, 1e-3 * double(queries) / 80000.0);
  EXPECT_CONTAINS(r.out, "own_ns_per_query ");
  const auto ti = r.out.find("\ntrace_ns_per_path_independent ");
  ASSERT_NE(ti, std::string::npos);
  EXPECT_GT(std::stod(r.out.substr(ti + 31)), 0.0);
  // The bidirectional estimator's figures beside the emitter side's; n/a where it cannot trace.
  for (const char* key : {"precision_cost_median_all_pairs_s ", "precision_cost_median_self_pairs_bidirectional_s ",
                          "precision_cost_median_all_pairs_bidirectional_s ", "time_to_1pct_worst_pair_bidirectional_s "})
    EXPECT_CONTAINS(r.out, key);
  const Result mirror = glint({"bench", "trace", src("scenes/mouse4.toml"), "--samples", "2000"});
  ASSERT_EQ(mirror.code, 0) << mirror.err;
  EXPECT_CONTAINS(mirror.out, "\nbidirectional n/a (the object's material is mirror");
}

TEST(CliRaytrace, TheSamplerIsASceneKeyRecordedInMeta) {
  // simulation.sampler: scrambled Sobol' points by default, independent draws on request; the
  // two agree within their errors, and the Sobol' errors are smaller.
  std::vector<std::vector<std::string>> rows[2];
  for (int i = 0; i < 2; ++i) {
    const fs::path out = scratch() / (i ? "sampler-independent" : "sampler-sobol");
    std::vector<std::string> args = {"simulate", src("scenes/mouse4-lambert.toml"), "--out", out.string()};
    if (i) args.insert(args.end(), {"--set", "simulation.sampler=\"independent\""});
    const Result r = glint(args);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(slurp(out / "meta.json"))["sampler"], i ? "independent" : "sobol");
    rows[i] = readCsv(out / "measurements.csv");
  }
  ASSERT_EQ(rows[0].size(), rows[1].size());
  for (std::size_t k = 1; k < rows[0].size(); ++k) {
    const double p0 = std::stod(rows[0][k][6]), s0 = std::stod(rows[0][k][7]);
    const double p1 = std::stod(rows[1][k][6]), s1 = std::stod(rows[1][k][7]);
    EXPECT_LT(std::abs(p0 - p1), 4.5 * std::hypot(s0, s1)) << "row " << k;
    EXPECT_LT(s0, s1) << "row " << k;
  }
  const Result bad = glint({"check", src("scenes/mouse4-lambert.toml"), "--set", "simulation.sampler=\"halton\""});
  EXPECT_EQ(bad.code, 2);
  EXPECT_CONTAINS(bad.err, "simulation.sampler must be sobol or independent");
}

TEST(CliRaytrace, TheBidirectionalEstimatorIsASceneKeyRecordedInMeta) {
  // simulation.estimator = "bidirectional" on the Lambert sphere: the same powers as the emitter
  // side within their errors, recorded in meta.json, the energy budget still closing, the same
  // bytes for any thread count; refused (exit 2, file, line and key) where it cannot trace.
  std::vector<std::vector<std::string>> rows[3];
  for (int i = 0; i < 3; ++i) {
    const fs::path out = scratch() / ("estimator-" + std::to_string(i));
    std::vector<std::string> args = {"simulate", src("scenes/mouse4-lambert.toml"), "--out", out.string(), "--threads", i == 2 ? "1" : "2"};
    if (i) args.insert(args.end(), {"--set", "simulation.estimator=\"bidirectional\""});
    const Result r = glint(args);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto meta = nlohmann::json::parse(slurp(out / "meta.json"));
    EXPECT_EQ(meta["estimator"], i ? "bidirectional" : "emitter");
    EXPECT_LT(meta["energy_budget"]["relative_closure"].get<double>(), 1e-9);
    rows[i] = readCsv(out / "measurements.csv");
  }
  ASSERT_EQ(rows[0].size(), rows[1].size());
  for (std::size_t k = 1; k < rows[0].size(); ++k) {
    const double p0 = std::stod(rows[0][k][6]), s0 = std::stod(rows[0][k][7]);
    const double p1 = std::stod(rows[1][k][6]), s1 = std::stod(rows[1][k][7]);
    EXPECT_GT(s1, 0.0) << "row " << k;
    EXPECT_LT(std::abs(p0 - p1), 4.5 * std::hypot(s0, s1)) << "row " << k;
    EXPECT_EQ(rows[1][k], rows[2][k]) << "row " << k;  // 2 threads and 1
  }
  const Result check = glint({"check", src("scenes/mouse4-lambert.toml"), "--set", "simulation.estimator=\"bidirectional\""});
  EXPECT_EQ(check.code, 0) << check.err;
  EXPECT_CONTAINS(check.out, ", estimator bidirectional\n");
  const Result bad = glint({"check", src("scenes/mouse4-lambert.toml"), "--set", "simulation.estimator=\"camera\""});
  EXPECT_EQ(bad.code, 2);
  EXPECT_CONTAINS(bad.err, "simulation.estimator must be emitter or bidirectional");
  // The mirror ball: named by the key, in the file, line and column of the override.
  const fs::path none = scratch() / "estimator-mirror";
  const Result mirror = glint({"simulate", src("scenes/mouse4.toml"), "--model", "raytrace", "--set",
                               "simulation.estimator=\"bidirectional\"", "--out", none.string()});
  EXPECT_EQ(mirror.code, 2);
  EXPECT_CONTAINS(mirror.err, "simulation.estimator: bidirectional needs reciprocal diffuse surfaces (lambert, phong or mixtures of "
                              "them), no [cover] and no fixed [[objects]], but the object's material is mirror");
  EXPECT_FALSE(fs::exists(none));
  // The gap study traces with the scene's estimator and records it.
  const fs::path gap = scratch() / "estimator-gap";
  const Result g = glint({"gap", src("scenes/mouse4-lambert.toml"), "--out", gap.string(), "--set", "simulation.samples=500", "--set",
                          "simulation.estimator=\"bidirectional\""});
  ASSERT_EQ(g.code, 0) << g.err;
  EXPECT_EQ(nlohmann::json::parse(slurp(gap / "summary.json"))["estimator"], "bidirectional");
}

TEST(CliRaytrace, EnergyBudgetCloses) {
  const fs::path out = scratch() / "budget";
  const Result r = glint({"simulate", src("scenes/trapezoidal-icositetrahedron.toml"), "--model", "raytrace", "--set",
                          "simulation.samples=3000", "--set", "simulation.max_bounces=1", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto meta = nlohmann::json::parse(slurp(out / "meta.json"));
  ASSERT_TRUE(meta["energy_budget"].is_object());
  const auto& b = meta["energy_budget"];
  EXPECT_LT(b["relative_closure"].get<double>(), 1e-6);
  const double e = b["emitted_W"], a = b["absorbed_W"], s = b["escaped_W"], d = b["detected_W"];
  EXPECT_NEAR((a + s + d) / e, 1.0, 1e-6);
  EXPECT_GT(a, 0.0);
  EXPECT_GT(d, 0.0);
  // 48 positions x 4 emitters of 2 pi I0 / (m + 1) = pi W each.
  EXPECT_NEAR(e, 48 * 4 * kPiForTest, 1e-9 * e);
}

TEST(CliRaytrace, HandWithBoard) {
  const fs::path out = scratch() / "hand_rt";
  const Result r = glint({"simulate", src("scenes/hand-left.toml"), "--model", "raytrace", "--set", "simulation.samples=3000",
                          "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "positions/s");
  const auto rows = readCsv(out / "measurements.csv");
  ASSERT_EQ(rows.size(), 1u + 5u * 16u);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_GT(std::stod(rows[i][6]), 0.0);
    EXPECT_LT(std::stod(rows[i][7]), 0.2 * std::stod(rows[i][6]));
  }
  const auto meta = nlohmann::json::parse(slurp(out / "meta.json"));
  EXPECT_LT(meta["energy_budget"]["relative_closure"].get<double>(), 1e-6);
}

namespace {
std::vector<double> readNpy(const fs::path& p) {
  const std::string s = slurp(p);
  const std::size_t hl = std::size_t(static_cast<unsigned char>(s[8])) | (std::size_t(static_cast<unsigned char>(s[9])) << 8);
  std::vector<double> v((s.size() - 10 - hl) / 8);
  std::memcpy(v.data(), s.data() + 10 + hl, v.size() * 8);
  return v;
}
}  // namespace

TEST(CliRaytrace, IrradianceMaps) {
  // The mirror sphere's reflected irradiance on the plane at the pixel holding receiver F2
  // matches F1 -> F2's power / A (a flat photodiode on the plane: P = resp A E_plane).
  const fs::path out = scratch() / "maps";
  const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--model", "raytrace", "--maps", "200", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* ext : {".npy", ".json", ".png"}) EXPECT_TRUE(fs::exists(out / "maps" / (std::string("pos0_F1") + ext))) << ext;
  const auto meta = nlohmann::json::parse(slurp(out / "maps" / "pos0_F1.json"));
  const auto m = readNpy(out / "maps" / "pos0_F1.npy");
  ASSERT_EQ(m.size(), 200u * 200u);
  const double ox = meta["origin_m"][0], oy = meta["origin_m"][1], w = meta["width_m"], h = meta["height_m"];
  const int j = int((0.09 - ox) / w * 200), i = int((0.05 - oy) / h * 200);
  const double E = m[std::size_t(i * 200 + j)];
  const auto rows = readCsv(out / "measurements.csv");
  const double P = std::stod(rows[2][6]);  // F1 -> F2
  EXPECT_NEAR(E * 1e-6 / P, 1.0, 0.03);
  // A Lambert sphere's Monte Carlo map is finite, non-negative and not blank.
  const fs::path out2 = scratch() / "maps_lambert";
  ASSERT_EQ(glint({"simulate", src("scenes/mouse4.toml"), "--model", "raytrace", "--set", "material.model=\"lambert\"",
                   "--set", "simulation.samples=20000", "--maps", "32", "--out", out2.string()}).code, 0);
  const auto ml = readNpy(out2 / "maps" / "pos0_F3.npy");
  double mx = 0;
  for (double v : ml) {
    EXPECT_TRUE(std::isfinite(v) && v >= 0);
    mx = std::max(mx, v);
  }
  EXPECT_GT(mx, 0.0);
  EXPECT_GT(fs::file_size(out2 / "maps" / "pos0_F3.png"), 100u);
  EXPECT_EQ(glint({"simulate", src("scenes/mouse4.toml"), "--maps", "32", "--out", out2.string()}).code, 2);
}

namespace {
// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n from Chebyshev guesses).
void gaussLegendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.assign(std::size_t(n), 0), w.assign(std::size_t(n), 0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPiForTest * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1, p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    x[std::size_t(i)] = z, w[std::size_t(i)] = 2 / ((1 - z * z) * dp * dp);
  }
}
}  // namespace

TEST(CliRaytrace, LambertIrradianceMapIsTheQuadratureOfTheSpheresRadiance) {
  // mouse4-lambert: F1 (I0 cos theta, 0.01 W/sr, at (3, 2, 0) cm) lights a Lambert sphere
  // (albedo 0.5, radius 0.5 cm, centre (5, 4, 3) cm). The map's flux over each quadrant of the
  // sensor-plane rectangle (sum of E times the pixel area) against the quadrature of the
  // sphere's radiance rho E_in / pi over the quadrant: cos at the sphere times cos at the plane
  // over the squared distance, midpoint on the sphere (in cos theta and phi, 150 x 300) and
  // 12 x 12 Gauss-Legendre points on the quadrant. Spread over seeds at 200000 samples: 0.4 %
  // of the total and 1.6 % of a quadrant.
  const fs::path out = scratch() / "maps_lambert_reference";
  const Result r = glint({"simulate", src("scenes/mouse4-lambert.toml"), "--samples", "200000", "--maps", "8", "--quiet", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto meta = nlohmann::json::parse(slurp(out / "maps" / "pos0_F1.json"));
  const auto m = readNpy(out / "maps" / "pos0_F1.npy");
  ASSERT_EQ(m.size(), 64u);
  ASSERT_EQ(meta["u"], nlohmann::json::parse("[1.0, 0.0, 0.0]"));
  ASSERT_EQ(meta["v"], nlohmann::json::parse("[0.0, 1.0, 0.0]"));
  const double ox = meta["origin_m"][0], oy = meta["origin_m"][1], W = meta["width_m"], H = meta["height_m"];
  const double c[3] = {0.05, 0.04, 0.03}, R = 0.005, rho = 0.5, I0 = 0.01, e[3] = {0.03, 0.02, 0.0};
  struct Patch {
    double x[3], n[3], L;  // point, normal, radiance times area (W / sr)
  };
  std::vector<Patch> sphere;
  const int nt = 150, np = 300;
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const double ct = 1 - 2 * (i + 0.5) / nt, st = std::sqrt(1 - ct * ct), ph = 2 * kPiForTest * (j + 0.5) / np;
      Patch p{{0, 0, 0}, {st * std::cos(ph), st * std::sin(ph), ct}, 0};
      double d[3], dd = 0, cin = 0;
      for (int k = 0; k < 3; ++k) p.x[k] = c[k] + R * p.n[k], d[k] = p.x[k] - e[k], dd += d[k] * d[k];
      for (int k = 0; k < 3; ++k) cin -= d[k] * p.n[k];
      const double ce = d[2] / std::sqrt(dd);
      cin /= std::sqrt(dd);
      if (ce <= 0 || cin <= 0) continue;
      p.L = rho / kPiForTest * I0 * ce * cin / dd * (4 * kPiForTest * R * R / (nt * np));
      sphere.push_back(p);
    }
  std::vector<double> gx, gw;
  gaussLegendre(12, gx, gw);
  double total = 0, totalMap = 0, quadrant[2][2], quadrantMap[2][2];
  for (int qi = 0; qi < 2; ++qi)
    for (int qj = 0; qj < 2; ++qj) {
      double q = 0;
      for (std::size_t a = 0; a < gx.size(); ++a)
        for (std::size_t b = 0; b < gx.size(); ++b) {
          const double y[3] = {ox + (qj + (gx[b] + 1) / 2) * W / 2, oy + (qi + (gx[a] + 1) / 2) * H / 2, 0};
          for (const Patch& p : sphere) {
            const double d[3] = {p.x[0] - y[0], p.x[1] - y[1], p.x[2] - y[2]}, dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            const double co = -(d[0] * p.n[0] + d[1] * p.n[1] + d[2] * p.n[2]), cy = d[2];
            if (co > 0 && cy > 0) q += gw[a] * gw[b] / 4 * (W / 2) * (H / 2) * p.L * co * cy / (dd * dd);
          }
        }
      double mq = 0;
      for (int i = 4 * qi; i < 4 * qi + 4; ++i)
        for (int j = 4 * qj; j < 4 * qj + 4; ++j) mq += m[std::size_t(i * 8 + j)] * W * H / 64;
      quadrant[qi][qj] = q, quadrantMap[qi][qj] = mq, total += q, totalMap += mq;
    }
  EXPECT_NEAR(totalMap / total, 1.0, 0.015) << totalMap << " W against " << total << " W";
  for (int qi = 0; qi < 2; ++qi)
    for (int qj = 0; qj < 2; ++qj) EXPECT_NEAR(quadrantMap[qi][qj] / quadrant[qi][qj], 1.0, 0.05) << "quadrant " << qi << " " << qj;
}

TEST(Cli, AbsurdMagnitudesAreInputErrors) {
  // Lengths beyond 1e6 m or sizes below 1e-12 m are input errors naming the key, not crashes.
  for (const char* set : {"object.radius=1e-300", "object.radius=1e300", "object.position=[1e300,0,0]", "object.scale=1e-320",
                          "positions.list=[[1e9,0,0]]"}) {
    const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--set", set, "--out", (scratch() / "absurd").string()});
    EXPECT_EQ(r.code, 2) << set << ": " << r.err;
    EXPECT_CONTAINS(r.err, std::string("--set ") + set + ": ");
  }
  EXPECT_FALSE(fs::exists(scratch() / "absurd" / "measurements.csv"));
}

// ---- the gap study ----

namespace {
std::map<std::string, std::size_t> columns(const std::vector<std::string>& header) {
  std::map<std::string, std::size_t> c;
  for (std::size_t i = 0; i < header.size(); ++i) c[header[i]] = i;
  return c;
}
}  // namespace

TEST(CliGap, IdealControlRowsLandOnTheTruthAndTheFilesFollowTheContract) {
  const fs::path out = scratch() / "gap_mouse4";
  const Result r = glint({"gap", src("scenes/mouse4.toml"), "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"gap.csv", "gap.npy", "pairs.csv", "summary.json", "summary.md"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto rows = readCsv(out / "gap.csv");
  EXPECT_EQ(slurp(out / "gap.csv").substr(0, slurp(out / "gap.csv").find('\n')),
            "position,input,model,method,status,x,y,z,scale,residual,true_x,true_y,true_z,error_x,error_y,error_z,error,"
            "surface_dx,surface_dy,surface_dz,surface_error,glint_dx,glint_dy,glint_dz,glint_error,glint_nearest_error");
  // 120 positions x (ideal, raytrace) x (sum: 6 methods, product: 6 rows of which 5 unsupported).
  ASSERT_EQ(rows.size(), 1u + 120u * 2u * 12u);
  const auto c = columns(rows[0]);
  const double diameter = std::sqrt(3.0 * 3.0 + 8.0 * 8.0) / 100;  // the largest distance: F1 (3,2) to F3 (6,10)
  std::size_t control = 0, unsupported = 0;
  double worst = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& row = rows[i];
    if (row[c.at("status")] == "unsupported") {
      ++unsupported;
      EXPECT_EQ(row[c.at("model")], "product");
      continue;
    }
    if (row[c.at("input")] != "ideal") continue;
    ++control;
    ASSERT_EQ(row[c.at("status")], "ok") << row[c.at("method")] << " position " << row[0];
    const double e = std::stod(row[c.at("error")]);
    worst = std::max(worst, e);
    EXPECT_LT(e, 1e-6 * diameter) << row[c.at("method")] << " (" << row[c.at("model")] << ") position " << row[0];
    // The error vector is the estimate minus the truth, and its length the error.
    const double ex = std::stod(row[c.at("x")]) - std::stod(row[c.at("true_x")]);
    EXPECT_NEAR(std::stod(row[c.at("error_x")]), ex, 1e-15);
    // The surface of a 5 mm ball is 5 mm from its centre.
    EXPECT_NEAR(std::stod(row[c.at("surface_error")]), 0.005, 1e-9);
  }
  EXPECT_EQ(control, 120u * 7u);
  EXPECT_EQ(unsupported, 120u * 2u * 5u);
  std::cout << "ideal-input control: worst error " << worst << " m = " << worst / diameter << " of the layout diameter\n";
  const auto js = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(js["positions"], 120);
  EXPECT_EQ(js["npy"]["shape"], nlohmann::json::parse("[120, 2, 2, 6, 12]"));
  bool found = false;
  for (const auto& e : js["entries"]) {
    for (const char* k : {"input", "model", "method", "positions", "ok_fraction", "error_m", "bias_m", "surface_error_m", "glint_error_m"})
      EXPECT_TRUE(e.contains(k)) << k;
    for (const char* k : {"mean", "median", "rms", "p95", "max"}) EXPECT_TRUE(e["error_m"].contains(k)) << k;
    if (e["input"] == "ideal" && e["method"] == "selig") {
      found = true;
      EXPECT_EQ(e["ok_fraction"], 1.0);
    }
  }
  EXPECT_TRUE(found);
  // gap.npy: the header and 120*2*2*6*12 float64 values.
  const std::string npy = slurp(out / "gap.npy");
  EXPECT_EQ(npy.substr(1, 5), "NUMPY");
  EXPECT_NE(npy.find("'shape': (120, 2, 2, 6, 12)"), std::string::npos);
  EXPECT_EQ(npy.size() % 16, (120u * 2 * 2 * 6 * 12 * 8) % 16);
  EXPECT_EQ(slurp(out / "summary.md").rfind("# Gap study", 0), 0u);
  // pairs.csv: 120 x 16 rows; the ratio after the best gain has geometric mean 1 at a position.
  const auto pr = readCsv(out / "pairs.csv");
  ASSERT_EQ(pr.size(), 1u + 120u * 16u);
  const auto pc = columns(pr[0]);
  double lsum = 0;
  for (std::size_t i = 1; i <= 16; ++i) lsum += std::log(std::stod(pr[i][pc.at("ratio_sum")]));
  EXPECT_NEAR(lsum, 0.0, 1e-10);
  // Bad flags are input errors.
  EXPECT_EQ(glint({"gap", src("scenes/mouse4.toml"), "--models", "cubic", "--out", (scratch() / "gap_bad").string()}).code, 2);
  EXPECT_EQ(glint({"gap", src("scenes/mouse4.toml"), "--methods", "magic", "--out", (scratch() / "gap_bad").string()}).code, 2);
  EXPECT_FALSE(fs::exists(scratch() / "gap_bad" / "gap.csv"));
}

TEST(CliGap, SameSeedSameBytesForAnyThreadCount) {
  // The Lambert scene has [noise], so all three inputs are in it.
  std::string files[2][5];
  const char* names[] = {"gap.csv", "gap.npy", "pairs.csv", "summary.json", "summary.md"};
  for (int t = 1; t <= 2; ++t) {
    const fs::path out = scratch() / ("gap_threads" + std::to_string(t));
    const Result r = glint({"gap", src("scenes/mouse4-lambert.toml"), "--set", "simulation.samples=2000", "--set",
                            "gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 7.0, 4.0], steps = [2, 2, 2] }", "--threads",
                            std::to_string(t), "--out", out.string()});
    ASSERT_EQ(r.code, 0) << r.err;
    for (int f = 0; f < 5; ++f) files[t - 1][f] = slurp(out / names[f]);
  }
  for (int f = 0; f < 5; ++f) EXPECT_EQ(files[0][f], files[1][f]) << names[f];
  EXPECT_NE(files[0][0].find(",noisy,"), std::string::npos);
}

TEST(CliGap, RaytracedPowersAreThoseOfSimulate) {
  // Without [gap] the study sweeps [positions] on the same random streams as `simulate`.
  const std::vector<std::string> sets = {"--set", "material.model=\"lambert\"", "--set", "simulation.samples=3000", "--set",
                                         "positions.grid={ min = [3.0, 3.0, 2.0], max = [7.0, 8.0, 4.0], steps = [2, 2, 2] }"};
  std::vector<std::string> a = {"simulate", src("scenes/sphere.toml"), "--model", "raytrace", "--out", (scratch() / "gs_sim").string()};
  std::vector<std::string> b = {"gap", src("scenes/sphere.toml"), "--out", (scratch() / "gs_gap").string()};
  a.insert(a.end(), sets.begin(), sets.end());
  b.insert(b.end(), sets.begin(), sets.end());
  ASSERT_EQ(glint(a).code, 0);
  ASSERT_EQ(glint(b).code, 0);
  const auto m = readCsv(scratch() / "gs_sim" / "measurements.csv");
  const auto p = readCsv(scratch() / "gs_gap" / "pairs.csv");
  ASSERT_EQ(m.size(), p.size());
  const auto pc = columns(p[0]);
  for (std::size_t i = 1; i < m.size(); ++i) {
    EXPECT_EQ(m[i][4] + m[i][5], p[i][pc.at("emitter")] + p[i][pc.at("receiver")]);
    const double x = std::stod(m[i][6]), y = std::stod(p[i][pc.at("raytrace")]);
    EXPECT_NEAR(y / x, 1.0, 1e-13) << i;
  }
}

TEST(CliGap, CalibratedLocaliserBeatsTheIdealModelOnHeldOutPositions) {
  // On positions not in the calibration sweep, the calibrated
  // localiser's RMS error is at least 3x lower than the best ideal-model method's.
  for (const char* scene : {"scenes/mouse4-lambert.toml", "scenes/hand-left.toml"}) {
    const fs::path out = scratch() / (std::string("cal_") + fs::path(scene).stem().string());
    const std::string model = (out / "model.json").string();
    fs::create_directories(out);
    // 5000 samples for the calibration and the gap study (the scenes ship 50000 and 20000;
    // docs/gap.md has their figures): the sanitized suite runs this too. The ratios here are
    // about 340x (mouse4-lambert) and 25x (hand-left), far above 3x.
    const Result c = glint({"calibrate", src(scene), "--out", model, "--set", "calibration.samples=5000"});
    ASSERT_EQ(c.code, 0) << c.err;
    const Result g = glint({"gap", src(scene), "--calibrated", model, "--out", out.string(), "--set", "simulation.samples=5000"});
    ASSERT_EQ(g.code, 0) << g.err;
    const auto js = nlohmann::json::parse(slurp(out / "summary.json"));
    EXPECT_EQ(js["calibrated_model"]["gap_positions_at_calibration_nodes"], 0) << scene;
    const double ideal = js["best_ideal_raytrace"]["rms_m"], cal = js["calibrated_raytrace"]["rms_m"];
    std::cout << scene << ": best ideal-model method " << js["best_ideal_raytrace"]["method"] << " RMS " << ideal * 1e3
              << " mm, calibrated RMS " << cal * 1e3 << " mm (" << ideal / cal << "x)\n";
    EXPECT_GE(ideal / cal, 3.0) << scene;
    EXPECT_EQ(js["calibrated_raytrace"]["ok_fraction"], 1.0) << scene;
    // glint localize --model MODEL runs the same localiser on a measurement file.
    const fs::path sim = out / "sim";
    ASSERT_EQ(glint({"simulate", src(scene), "--model", "raytrace", "--out", sim.string(), "--set", "simulation.samples=5000"}).code, 0);
    const Result l = glint({"localize", src(scene), "--measurements", (sim / "measurements.csv").string(), "--model", model});
    ASSERT_EQ(l.code, 0) << l.err;
    const auto est = readCsv(sim / "estimates.csv");
    ASSERT_GT(est.size(), 1u);
    for (std::size_t i = 1; i < est.size(); ++i) {
      EXPECT_EQ(est[i][1], "calibrated");
      EXPECT_EQ(est[i][2], "ok");
    }
  }
  // The bound against the calibrated model at the scene's own [noise], at the gap positions:
  // the calibrated localiser's errors on the gap's noisy input are as large as it says. For an
  // efficient unbiased estimator e^T C^-1 e is chi^2 with 3 degrees of freedom (mean 3, median
  // 2.37); the model's own interpolation error may add a little.
  {
    const fs::path out = scratch() / "cal_mouse4-lambert";
    const Result b = glint({"crlb", src("scenes/mouse4-lambert.toml"), "--set",
                            "positions.grid={ min = [3.5, 3.5, 2.5], max = [7.5, 8.5, 5.5], steps = [5, 6, 4] }", "--model",
                            (out / "model.json").string(), "--noise", "scene", "--out", (out / "crlb.csv").string()});
    ASSERT_EQ(b.code, 0) << b.err;
    const auto bound = readCsv(out / "crlb.csv"), gap = readCsv(out / "gap.csv");
    ASSERT_EQ(bound.size(), 121u);
    std::vector<double> m2;
    for (std::size_t i = 1; i < gap.size(); ++i) {
      if (gap[i][1] != "noisy" || gap[i][2] != "calibrated" || gap[i][4] != "ok") continue;
      const auto& c = bound[std::size_t(std::stoul(gap[i][0])) + 1];
      for (int a = 0; a < 3; ++a) ASSERT_NEAR(std::stod(c[std::size_t(1 + a)]), std::stod(gap[i][std::size_t(10 + a)]), 1e-12);
      Eigen::Matrix3d C;
      C << std::stod(c[4]), std::stod(c[5]), std::stod(c[6]), std::stod(c[5]), std::stod(c[7]), std::stod(c[8]), std::stod(c[6]),
          std::stod(c[8]), std::stod(c[9]);
      const Eigen::Vector3d e(std::stod(gap[i][13]), std::stod(gap[i][14]), std::stod(gap[i][15]));
      m2.push_back(e.dot(C.ldlt().solve(e)));
    }
    ASSERT_EQ(m2.size(), 120u);
    // The gap study's summary quotes the same bound.
    double sum2 = 0;
    for (std::size_t i = 1; i < bound.size(); ++i) sum2 += std::pow(std::stod(bound[i][10]), 2);
    const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
    ASSERT_TRUE(summary.contains("noise_bound")) << "[noise] and a calibrated model";
    EXPECT_EQ(summary["noise_bound"]["positions"], 120);
    EXPECT_NEAR(summary["noise_bound"]["sqrt_trace_m"]["rms"].get<double>(), std::sqrt(sum2 / 120.0), 1e-12);
    EXPECT_GT(summary["noise_bound"]["calibrated_noisy_rms_m"].get<double>(), 0.0);
    const std::string md = slurp(out / "summary.md");
    EXPECT_CONTAINS(md, "Cramer-Rao bound against the calibrated model at the scene's [noise]");
    // glint report, reusing the study, draws the bound against its model at the scene's noise
    // and quotes the same figures; a model changed since the study is not used.
    const std::size_t at = md.find("sqrt(trace) RMS ");
    ASSERT_NE(at, std::string::npos);
    const std::string figures = md.substr(at, md.find(" over ", at) - at);  // "sqrt(trace) RMS .. mm, median .. mm, max .. mm"
    auto report = [&](const std::string& name) {
      const fs::path rep = scratch() / name;
      fs::remove_all(rep);
      fs::create_directories(rep / "gap");
      for (const char* f : {"gap.csv", "gap.npy", "pairs.csv", "summary.json", "summary.md"}) fs::copy_file(out / f, rep / "gap" / f);
      const Result r = glint({"report", src("scenes/mouse4-lambert.toml"), "--out", rep.string(), "--width", "200", "--set",
                              "simulation.samples=5000"});
      EXPECT_EQ(r.code, 0) << r.err;
      EXPECT_CONTAINS(r.out, "reusing the gap study");
      return slurp(rep / "report.html");
    };
    const std::string html = report("cal_report");
    EXPECT_CONTAINS(html, "against the gap study's calibrated model");
    EXPECT_CONTAINS(html, "At 120 of the gap study's 120 positions: " + figures + "; the calibrated localiser on the noisy input");
    EXPECT_EQ(html.find("1 % of the power"), std::string::npos);
    const std::string modelBytes = slurp(out / "model.json");
    {
      auto j = nlohmann::json::parse(modelBytes);
      j["provenance"] = "another calibration";
      std::ofstream(out / "model.json") << j.dump(1);
    }
    const std::string changed = report("cal_report_changed");
    std::ofstream(out / "model.json", std::ios::binary) << modelBytes;
    EXPECT_CONTAINS(changed, "has changed since the study ran");
    EXPECT_CONTAINS(changed, "1 % of the power");
    std::sort(m2.begin(), m2.end());
    const double mean = std::accumulate(m2.begin(), m2.end(), 0.0) / double(m2.size()), median = 0.5 * (m2[59] + m2[60]);
    std::cout << "calibrated, noisy input: mean e^T C^-1 e " << mean << ", median " << median << " (chi^2_3: 3, 2.37)\n";
    EXPECT_GT(mean, 2.3);
    EXPECT_LT(mean, 4.5);
    EXPECT_GT(median, 1.7);
    EXPECT_LT(median, 3.2);
    const Result outside = glint({"crlb", src("scenes/mouse4-lambert.toml"), "--model", (out / "model.json").string(), "--noise", "scene",
                                  "--set", "positions.grid={ min = [5.0, 5.0, 9.0], max = [5.0, 5.0, 9.0], steps = [1, 1, 1] }",
                                  "--out", (out / "outside.csv").string()});
    ASSERT_EQ(outside.code, 0) << outside.err;
    EXPECT_CONTAINS(slurp(out / "outside.csv"), "outside the calibrated box, where the model is not known");
    // The map draws the same bound inside the box and warns when a slice misses the box.
    const Result map = glint({"plot", "crlb", src("scenes/mouse4-lambert.toml"), "--model", (out / "model.json").string(), "--noise",
                              "scene", "--slice", "z=4", "--out", (out / "crlb.svg").string()});
    ASSERT_EQ(map.code, 0) << map.err;
    EXPECT_CONTAINS(slurp(out / "crlb.svg"), "calibrated model, the scene's [noise], gain unknown");
    EXPECT_EQ(map.err.find("warning"), std::string::npos) << map.err;
    const Result above = glint({"plot", "crlb", src("scenes/mouse4-lambert.toml"), "--model", (out / "model.json").string(), "--noise",
                                "scene", "--slice", "z=9", "--out", (out / "above.png").string()});
    ASSERT_EQ(above.code, 0) << above.err;
    EXPECT_CONTAINS(above.err, "warning: plot crlb: the Cramer-Rao bound is missing at every cell of the slice: outside the calibrated box");
    EXPECT_EQ(above.err.find("GDOP is missing"), std::string::npos) << "GDOP is the geometry's: " << above.err;
    const Result quiet = glint({"crlb", src("scenes/mouse4.toml"), "--noise", "scene", "--out", (out / "quiet.csv").string()});
    EXPECT_EQ(quiet.code, 2);
    EXPECT_CONTAINS(quiet.err, "mouse4.toml has no [noise] table");
    EXPECT_FALSE(fs::exists(out / "quiet.csv"));
    // Against an ideal model the scene's noise needs the board's gain: the default gain of 1 W m^2
    // gives powers of tens of watts, so the command warns (and not with the gain set, or rel=).
    const Result ideal = glint({"crlb", src("scenes/mouse4-lambert.toml"), "--noise", "scene", "--out", (out / "ideal.csv").string()});
    EXPECT_EQ(ideal.code, 0) << ideal.err;
    EXPECT_CONTAINS(ideal.err, "warning: crlb: the scene's [noise] on the ideal sum model at simulation.gain = 1 W m^2, the default");
    EXPECT_CONTAINS(ideal.err, "the bound holds for no real board");
    for (const auto& extra : {std::vector<std::string>{"--noise", "scene", "--set", "simulation.gain=5e-11"},
                                                 std::vector<std::string>{"--noise", "rel=0.01"},
                                                 std::vector<std::string>{"--noise", "scene", "--model", (out / "model.json").string()}}) {
      std::vector<std::string> args = {"crlb", src("scenes/mouse4-lambert.toml"), "--out", (out / "ideal.csv").string()};
      args.insert(args.end(), extra.begin(), extra.end());
      const Result r = glint(args);
      EXPECT_EQ(r.code, 0) << r.err;
      EXPECT_EQ(r.err.find("warning"), std::string::npos) << extra[1] << ": " << r.err;
    }
    const Result plotIdeal = glint({"plot", "crlb", src("scenes/mouse4-lambert.toml"), "--noise", "scene", "--out", (out / "ideal.png").string()});
    EXPECT_EQ(plotIdeal.code, 0) << plotIdeal.err;
    EXPECT_CONTAINS(plotIdeal.err, "warning: plot crlb: the scene's [noise] on the ideal sum model at simulation.gain = 1 W m^2");
    // glint simulate's measured column of an ideal model is drawn at the same powers.
    const Result simIdeal = glint({"simulate", src("scenes/mouse4-lambert.toml"), "--model", "ideal-sum", "--out", (out / "si").string()});
    EXPECT_EQ(simIdeal.code, 0) << simIdeal.err;
    EXPECT_CONTAINS(simIdeal.err, "warning: simulate: the scene's [noise] on the ideal sum model at simulation.gain = 1 W m^2, the default");
    EXPECT_CONTAINS(simIdeal.err, "the measured column is the reading of no real board");
    for (const auto& extra : {std::vector<std::string>{"--model", "ideal-sum", "--set", "simulation.gain=5e-11"},
                              std::vector<std::string>{"--model", "raytrace", "--set", "simulation.samples=500"}}) {
      std::vector<std::string> args = {"simulate", src("scenes/mouse4-lambert.toml"), "--out", (out / "si").string()};
      args.insert(args.end(), extra.begin(), extra.end());
      const Result r = glint(args);
      EXPECT_EQ(r.code, 0) << r.err;
      EXPECT_EQ(r.err.find("warning"), std::string::npos) << extra[1] << ": " << r.err;
    }
  }
  // A model of another layout, or no model at all, is an input error.
  const std::string model = (scratch() / "cal_mouse4-lambert" / "model.json").string();
  const fs::path sim = scratch() / "cal_mouse4-lambert" / "sim";
  // A model calibrated on another light (here another material) is used, with a warning; the
  // gap study records it in summary.json.
  {
    const Result other = glint({"localize", src("scenes/mouse4-lambert.toml"), "--set", "material.reflectance=0.3", "--measurements",
                                (sim / "measurements.csv").string(), "--model", model, "--out", (scratch() / "x.csv").string()});
    EXPECT_EQ(other.code, 0) << other.err;
    EXPECT_CONTAINS(other.err, "warning: localize: " + model + " was calibrated on a scene whose material differs from");
    const fs::path g = scratch() / "cal_other";
    const Result og = glint({"gap", src("scenes/mouse4-lambert.toml"), "--set", "material.reflectance=0.3", "--set",
                             "gap.grid={ min = [5.0, 5.0, 4.0], max = [5.0, 5.0, 4.0], steps = [1, 1, 1] }", "--set",
                             "simulation.samples=2000", "--calibrated", model, "--out", g.string()});
    EXPECT_EQ(og.code, 0) << og.err;
    EXPECT_CONTAINS(og.err, "warning: gap: " + model + " was calibrated on a scene whose material differs from");
    const auto js = nlohmann::json::parse(slurp(g / "summary.json"));
    EXPECT_CONTAINS(js["calibrated_model"].value("scene_differs", ""), "whose material differs from");
    // The report lists it, and draws no bound against a model of another light.
    const fs::path rep = scratch() / "cal_other_report";
    fs::remove_all(rep);
    fs::create_directories(rep);
    fs::copy(g, rep / "gap", fs::copy_options::recursive);
    const Result rr = glint({"report", src("scenes/mouse4-lambert.toml"), "--set", "material.reflectance=0.3", "--set",
                             "gap.grid={ min = [5.0, 5.0, 4.0], max = [5.0, 5.0, 4.0], steps = [1, 1, 1] }", "--set",
                             "simulation.samples=2000", "--out", rep.string(), "--width", "200"});
    EXPECT_EQ(rr.code, 0) << rr.err;
    EXPECT_CONTAINS(rr.out, "reusing the gap study");
    const std::string html = slurp(rep / "report.html");
    EXPECT_CONTAINS(html, "<li>The calibrated localiser's model: ");
    EXPECT_CONTAINS(html, "calibrated model is not of this scene's light");
    EXPECT_CONTAINS(html, "1 % of the power");
    const auto same = nlohmann::json::parse(slurp(scratch() / "cal_mouse4-lambert" / "summary.json"));
    EXPECT_FALSE(same["calibrated_model"].contains("scene_differs")) << "calibrated on the study's own scene";
    fs::remove(scratch() / "x.csv");
  }
  const Result moved = glint({"localize", src("scenes/mouse4-lambert.toml"), "--set", "sensors[0].position=[3.0,2.5,0.0]",
                              "--measurements", (sim / "measurements.csv").string(), "--model", model, "--out", (scratch() / "x.csv").string()});
  EXPECT_EQ(moved.code, 2);
  EXPECT_CONTAINS(moved.err, "sensors[0]: F1 is not where the scene puts it");
  const Result none = glint({"localize", src("scenes/mouse4-lambert.toml"), "--measurements", (sim / "measurements.csv").string(),
                             "--model", "no/such/model.json", "--out", (scratch() / "x.csv").string()});
  EXPECT_EQ(none.code, 2);
  EXPECT_CONTAINS(none.err, "--model no/such/model.json");
  EXPECT_FALSE(fs::exists(scratch() / "x.csv"));
  EXPECT_EQ(glint({"calibrate", src("scenes/mouse4-lambert.toml"), "--form", "spline", "--out", (scratch() / "y.json").string()}).code, 2);
}

// ---- layout analysis and optimisation ----

TEST(CliLayout, SquareIsDegenerateAndFig3NearlySo) {
  const fs::path out = scratch() / "layout_square";
  const Result r = glint({"layout", "analyze", src("scenes/mouse4.toml"), "--set", "sensors[0].position=[2.0,2.0,0.0]", "--set",
                          "sensors[1].position=[9.0,2.0,0.0]", "--set", "sensors[2].position=[9.0,9.0,0.0]", "--set",
                          "sensors[3].position=[2.0,9.0,0.0]", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "DEGENERATE");
  const auto js = nlohmann::json::parse(slurp(out / "analysis.json"));
  EXPECT_TRUE(js["degenerate"].get<bool>());
  EXPECT_TRUE(js["eq20"]["degenerate"].get<bool>());
  EXPECT_LT(js["centre_coincidence"].get<double>(), 1e-12);
  EXPECT_TRUE(js["crlb_worst_m"].is_null());  // singular everywhere
  // 000's Fig. 3 layout: centres nearly coincide (a warning), eq. 20 inverts, 120 positions.
  const fs::path o2 = scratch() / "layout_fig3";
  const Result f = glint({"layout", "analyze", src("scenes/mouse4.toml"), "--out", o2.string()});
  ASSERT_EQ(f.code, 0) << f.err;
  EXPECT_CONTAINS(f.err, "nearly coincide");
  const auto j2 = nlohmann::json::parse(slurp(o2 / "analysis.json"));
  EXPECT_FALSE(j2["degenerate"].get<bool>());
  EXPECT_EQ(j2["eq20"]["rank"], 8);
  EXPECT_LT(j2["eq20"]["round_trip_error_m"].get<double>(), 1e-12);
  EXPECT_EQ(readCsv(o2 / "layout.csv").size(), 121u);
  EXPECT_EQ(readCsv(o2 / "centres.csv").size(), 5u);
  EXPECT_EQ(glint({"layout", "analyze", src("scenes/mouse4.toml"), "--set", "sensors[0].position=[2.0,2.0,1.0]", "--out",
                   (scratch() / "layout_tilted").string()}).code, 2);
}

TEST(CliLayout, PaperFig10MovedF2IsMoreRobust) {
  // 000 Section IX.C: moving F2 from (9, 5) to (9, 1) makes the intersection curves at
  // (4, 3.5, 2) less parallel and the position better determined; glint's third layout,
  // with a larger centre quadrilateral, more so.
  const fs::path out = scratch() / "fig10";
  const Result r = glint({"paper", "fig10", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  std::cout << r.out;
  const auto js = nlohmann::json::parse(slurp(out / "fig10.json"));
  ASSERT_EQ(js.size(), 3u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_GT(js[k + 1]["min_curve_angle_deg"].get<double>(), js[k]["min_curve_angle_deg"].get<double>()) << k;
    EXPECT_GT(js[k + 1]["mean_curve_angle_deg"].get<double>(), js[k]["mean_curve_angle_deg"].get<double>()) << k;
    EXPECT_LT(js[k + 1]["crlb_sqrt_trace_m"].get<double>(), js[k]["crlb_sqrt_trace_m"].get<double>()) << k;
    EXPECT_GT(js[k + 1]["centre_area_cm2"].get<double>(), js[k]["centre_area_cm2"].get<double>()) << k;
  }
}

TEST(CliLayout, OptimiserPutsEbrahimianScholtzReceiversAtTheCorners) {
  // 004 Section III: minimising the worst uncertainty area S (eq. 6) over a triangular area
  // puts the three receivers at its corners. On N interior points the optimum lies within
  // about one grid step of them (and converges as N grows); its S is no worse than theirs.
  for (const char* grid : {"48", "96"}) {
    const Result r = glint({"paper", "ebrahimian", "--grid", grid});
    ASSERT_EQ(r.code, 0) << r.err;
    std::cout << r.out;
    const double step = 10.0 / std::stod(grid);
    std::set<std::string> corners;
    std::istringstream in(r.out);
    double optimum = 0, atCorners = 0;
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("optimum worst S", 0) == 0) std::sscanf(line.c_str(), "optimum worst S %lf (receivers at the corners: %lf)", &optimum, &atCorners);
      if (line.rfind("receiver ", 0) != 0) continue;
      const auto at = line.find("nearest corner V");
      corners.insert(line.substr(at + 15, 2));
      double dist = 0;
      std::sscanf(line.c_str() + line.find("at distance") + 12, "%lf", &dist);
      EXPECT_LT(dist, 1.5 * step) << line;
    }
    EXPECT_EQ(corners.size(), 3u) << "each receiver at a different corner";
    EXPECT_GT(atCorners, 0.0);
    EXPECT_LE(optimum, atCorners * (1 + 1e-9));
    EXPECT_GT(optimum, 0.99 * atCorners);
  }
}

TEST(CliLayout, OptimizeImprovesTheCrlbAndRunsGapRms) {
  const fs::path out = scratch() / "opt.toml";
  // Small budgets: the sanitized suite runs this too (the note reports the default run).
  const std::vector<std::string> args = {"layout", "optimize", src("scenes/mouse4.toml"), "--board", "1,1;11,1;11,11;1,11",
                                         "--objective", "crlb-worst", "--restarts", "1", "--global-evaluations", "500",
                                         "--max-evaluations", "150", "--out", out.string()};
  const Result r = glint(args);
  ASSERT_EQ(r.code, 0) << r.err;
  std::cout << r.out;
  double before = 0, after = 0;
  std::sscanf(r.out.c_str() + r.out.find("| crlb-worst (m) |"), "| crlb-worst (m) | %lf | %lf |", &before, &after);
  EXPECT_GT(before / after, 10.0);
  // The written scene is a valid scene whose worst CRLB is the reported one.
  const fs::path an = scratch() / "opt_analyze";
  ASSERT_EQ(glint({"layout", "analyze", out.string(), "--out", an.string()}).code, 0);
  const auto js = nlohmann::json::parse(slurp(an / "analysis.json"));
  EXPECT_NEAR(js["crlb_worst_m"].get<double>() / after, 1.0, 1e-5);
  // Deterministic for a seed.
  const std::string first = slurp(out);
  ASSERT_EQ(glint(args).code, 0);
  EXPECT_EQ(slurp(out), first);
  // gap-rms with the ray-traced mirror ball: runs, and never ends worse than the start.
  const Result g = glint({"layout", "optimize", src("scenes/mouse4.toml"), "--board", "1,1;11,1;11,11;1,11", "--objective", "gap-rms",
                          "--restarts", "0", "--max-evaluations", "20"});
  ASSERT_EQ(g.code, 0) << g.err;
  std::cout << g.out;
  double gb = 0, ga = 0;
  std::sscanf(g.out.c_str() + g.out.find("| gap-rms (m) |"), "| gap-rms (m) | %lf | %lf |", &gb, &ga);
  EXPECT_LE(ga, gb);
  // Five sensors on the four-sensor scene: a copy of F4 named S5 is added and placed too.
  const fs::path five = scratch() / "opt5.toml";
  const Result r5 = glint({"layout", "optimize", src("scenes/mouse4.toml"), "--sensors", "5", "--board", "1,1;11,1;11,11;1,11",
                           "--restarts", "0", "--global-evaluations", "200", "--max-evaluations", "100", "--out", five.string()});
  ASSERT_EQ(r5.code, 0) << r5.err;
  const Result c5 = glint({"check", five.string()});
  ASSERT_EQ(c5.code, 0) << c5.err;
  EXPECT_CONTAINS(c5.out, "sensors: 5");
  EXPECT_CONTAINS(slurp(five), "name = 'S5'");
  // Bad input.
  EXPECT_EQ(glint({"layout", "optimize", src("scenes/mouse4.toml"), "--sensors", "2", "--board", "1,1;11,1;11,11"}).code, 2);
  EXPECT_EQ(glint({"layout", "optimize", src("scenes/mouse4.toml"), "--board", "1,1;11"}).code, 2);
  EXPECT_EQ(glint({"layout", "optimize", src("scenes/mouse4.toml"), "--board", "1,1;11,1;11,11", "--objective", "best"}).code, 2);
}

// ---- never lose a result ----

// Fault injection for a test's lifetime: every 5th Monte Carlo sample of each (position,
// emitter) has a NaN throughput (TraceOptions::faultNonFiniteEvery).
struct NonFiniteFaults {
  NonFiniteFaults() { ::setenv("GLINT_FAULT_NONFINITE_EVERY", "5", 1); }
  ~NonFiniteFaults() { ::unsetenv("GLINT_FAULT_NONFINITE_EVERY"); }
};

TEST(CliRobust, KilledSweepResumesToTheSameBytes) {
  // Every 5th Monte Carlo sample is poisoned with a NaN (fault injection): its count per
  // emitter must survive the kill through the journal like the energy budget.
  const NonFiniteFaults faults;
  const std::string grid = "positions.grid={ min = [3.0, 3.0, 2.0], max = [8.0, 9.0, 6.0], steps = [6, 7, 5] }";
  // A target the 6000 samples miss: the rows above it are journalled with the blocks.
  std::vector<std::string> args = {"simulate", src("scenes/mouse4-lambert.toml"), "--set", grid, "--set", "simulation.samples=6000",
                                   "--target-rel-error", "0.002", "--threads", "1", "--quiet", "--out"};
  const fs::path full = scratch() / "resume_full", killed = scratch() / "resume_killed";
  auto with = [&](const fs::path& out, bool resume) {
    std::vector<std::string> a = args;
    a.push_back(out.string());
    if (resume) a.push_back("--resume");
    return a;
  };
  ASSERT_EQ(glint(with(full, false)).code, 0);
  // Start the same run, and SIGKILL it once two blocks are journalled.
  const std::vector<std::string> a = with(killed, false);
  std::vector<char*> argv;
  std::string exe = GLINT_EXE;
  argv.push_back(exe.data());
  std::vector<std::string> store(a.begin(), a.end());
  for (auto& s : store) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (!::freopen("/dev/null", "w", stdout)) ::_exit(126);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  const fs::path journal = killed / "measurements.csv.journal";
  int lines = 0;
  for (int t = 0; t < 3000 && lines < 3; ++t) {
    ::usleep(10000);
    const std::string j = slurp(journal);
    lines = int(std::count(j.begin(), j.end(), '\n'));
  }
  ::kill(pid, SIGKILL);
  int st = 0;
  ::waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st)) << "the sweep finished before it could be killed";
  EXPECT_GE(lines, 3);
  EXPECT_FALSE(fs::exists(killed / "measurements.csv")) << "no final file from a killed run";
  EXPECT_TRUE(fs::exists(killed / "measurements.csv.partial"));
  const Result r = glint(with(killed, true));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "resume: ");
  EXPECT_EQ(slurp(killed / "measurements.csv"), slurp(full / "measurements.csv"));
  auto m1 = nlohmann::json::parse(slurp(full / "meta.json")), m2 = nlohmann::json::parse(slurp(killed / "meta.json"));
  EXPECT_EQ(m1["energy_budget"], m2["energy_budget"]);
  EXPECT_EQ(m1["samples_used"], m2["samples_used"]);  // the journal's records carry the samples drawn
  EXPECT_EQ(m2["samples_used"]["runs"], 4 * 210);
  // 210 positions x 6000 samples, every 5th poisoned: 252000 per emitter, none in the outputs.
  EXPECT_EQ(m1["non_finite_samples"], m2["non_finite_samples"]);
  EXPECT_GT(m1["target_rel_error_missed"]["rows"].get<int>(), 0);
  EXPECT_EQ(m1["target_rel_error_missed"], m2["target_rel_error_missed"]);
  EXPECT_EQ(m2["non_finite_samples"]["total"], 4 * 252000);
  for (const char* e : {"F1", "F2", "F3", "F4"}) EXPECT_EQ(m2["non_finite_samples"]["per_emitter"][e], 252000) << e;
  EXPECT_EQ(slurp(killed / "measurements.csv").find("nan"), std::string::npos);
  EXPECT_CONTAINS(r.err, "Monte Carlo samples or deterministic terms met a NaN or an infinity");
  EXPECT_FALSE(fs::exists(journal));
  EXPECT_FALSE(fs::exists(killed / "measurements.csv.partial"));
  // A journal of another run is refused, naming the file.
  std::ofstream(killed / "measurements.csv.journal") << "glint-journal 1 something else\n1 100 0 0 0 0 0\n";
  std::ofstream(killed / "measurements.csv.partial") << "x";
  const Result bad = glint(with(killed, true));
  EXPECT_EQ(bad.code, 2);
  EXPECT_CONTAINS(bad.err, "measurements.csv.journal: written by another run");
}

TEST(CliRobust, ARefusedRunLeavesNoFolderAndNoLockBehind) {
  // Refused before they write (too little disk, too much memory): exit 2, and the folders
  // the run created (parents and subfolders included) and its lock file are gone again; a
  // folder that was there stays, empty. Runs that write keep their folder.
  const std::string huge = "{ min = [1.0, 1.0, 1.0], max = [2.0, 2.0, 2.0], steps = [2000, 2000, 2000] }";
  const std::string m4 = src("scenes/mouse4.toml");
  const fs::path base = scratch() / "refused";
  fs::create_directories(base / "there");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"simulate", m4, "--set", "positions.grid=" + huge, "--out", "{O}"}, "free: free some space"},
      {{"simulate", m4, "--model", "raytrace", "--set", "positions.grid=" + huge, "--out", "{O}/"}, "free: free some space"},
      {{"gap", m4, "--set", "gap.grid=" + huge, "--out", "{O}"}, "of memory, more than the limit"},
      {{"calibrate", m4, "--set", "calibration.grid=" + huge, "--out", "{O}/model.json"}, "of memory, more than the limit"},
      // The report makes its gap/ folder before its study is refused.
      {{"report", m4, "--set", "gap.grid=" + huge, "--out", "{O}", "--quiet"}, "of memory, more than the limit"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    for (const fs::path& out : {base / ("new" + std::to_string(k)) / "a" / "b", base / "there"}) {
      std::vector<std::string> args = cases[k].first;
      for (auto& a : args)
        if (const auto p = a.find("{O}"); p != std::string::npos) a.replace(p, 3, out.string());
      const Result r = glint(args);
      EXPECT_EQ(r.code, 2) << args[0] << " " << out << ": " << r.err;
      EXPECT_CONTAINS(r.err, cases[k].second);
    }
    EXPECT_FALSE(fs::exists(base / ("new" + std::to_string(k)))) << cases[k].first[0] << " left its folders";
    ASSERT_TRUE(fs::is_directory(base / "there"));
    EXPECT_TRUE(fs::is_empty(base / "there")) << cases[k].first[0] << " left a file in a folder that was there";
  }
  const fs::path ok = base / "ok" / "sim";
  ASSERT_EQ(glint({"simulate", m4, "--out", ok.string(), "--quiet"}).code, 0);
  EXPECT_TRUE(fs::exists(ok / "measurements.csv"));
}

TEST(CliRobust, NonFiniteDeterministicTermsAreDroppedAndCounted) {
  // Every deterministic term NaN (fault injection): the mirror ball's pairs are its glints
  // alone, so each of the 4 emitters drops one per receiver at each of the 2 positions; the
  // file holds zeros, not NaN, meta.json counts them, and the run warns (exit 0).
  ::setenv("GLINT_FAULT_NONFINITE_TERMS", "1", 1);
  const fs::path out = scratch() / "nonfinite-terms";
  const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--model", "raytrace", "--set", "positions.list=[[5.0, 4.0, 4.0], [6.0, 5.0, 3.0]]",
                          "--out", out.string()});
  ::unsetenv("GLINT_FAULT_NONFINITE_TERMS");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "32 Monte Carlo samples or deterministic terms met a NaN or an infinity");
  const auto m = nlohmann::json::parse(slurp(out / "meta.json"));
  EXPECT_EQ(m["non_finite_samples"]["total"], 32);
  for (const char* e : {"F1", "F2", "F3", "F4"}) EXPECT_EQ(m["non_finite_samples"]["per_emitter"][e], 8) << e;
  const auto rows = readCsv(out / "measurements.csv");
  ASSERT_EQ(rows.size(), 33u);
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(std::stod(rows[i][6]), 0.0) << i;
}

TEST(CliRobust, KilledGapStudyResumesToTheSameBytes) {
  const NonFiniteFaults faults;  // their counts come back from the journal too
  // glint gap journals the traced blocks in DIR/gap.journal; --resume keeps them.
  const std::vector<std::string> base = {"gap", src("scenes/mouse4-lambert.toml"), "--set", "simulation.samples=8000", "--threads", "1",
                                         "--quiet", "--out"};
  const fs::path full = scratch() / "gapresume_full", killed = scratch() / "gapresume_killed";
  auto with = [&](const fs::path& out, bool resume) {
    std::vector<std::string> a = base;
    a.push_back(out.string());
    if (resume) a.push_back("--resume");
    return a;
  };
  ASSERT_EQ(glint(with(full, false)).code, 0);
  std::vector<std::string> store = with(killed, false);
  std::string exe = GLINT_EXE;
  std::vector<char*> argv{exe.data()};
  for (auto& s : store) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (!::freopen("/dev/null", "w", stdout)) ::_exit(126);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  const fs::path journal = killed / "gap.journal";
  int lines = 0;
  for (int t = 0; t < 6000 && lines < 4; ++t) {
    ::usleep(10000);
    const std::string j = slurp(journal);
    lines = int(std::count(j.begin(), j.end(), '\n'));
  }
  ::kill(pid, SIGKILL);
  int st = 0;
  ::waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st)) << "the study finished before it could be killed";
  EXPECT_FALSE(fs::exists(killed / "summary.json"));
  const Result r = glint(with(killed, true));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "resume: ");
  for (const char* f : {"gap.csv", "gap.npy", "pairs.csv", "summary.json", "summary.md"})
    EXPECT_EQ(slurp(killed / f), slurp(full / f)) << f;
  // 120 gap positions x 8000 samples, every 5th poisoned: 192000 per emitter.
  const auto summary = nlohmann::json::parse(slurp(killed / "summary.json"));
  EXPECT_EQ(summary["non_finite_samples"]["total"], 4 * 192000);
  EXPECT_EQ(summary["non_finite_samples"]["per_emitter"]["F3"], 192000);
  EXPECT_FALSE(fs::exists(journal));
}

TEST(Cli, EveryNamedHandPoseChecksTracesRendersAndExports) {
  // Each named pose of the WebXR hand: glint check names it and the joints it moved; the
  // posed mesh loads in the ray tracer (finite, positive powers) and in the renderer; glint
  // mesh --pose exports it.
  for (const char* pose : {"open", "fist", "point", "pinch", "flat"}) {
    const std::string set = std::string("object.pose=\"") + pose + "\"";
    const Result c = glint({"check", src("scenes/hand-left.toml"), "--set", set});
    ASSERT_EQ(c.code, 0) << pose << "\n" << c.err;
    if (std::string(pose) != "open") {
      EXPECT_CONTAINS(c.out, std::string("pose: ") + pose + "; ");
    }
    const fs::path out = scratch() / (std::string("pose-") + pose);
    const Result s = glint({"simulate", src("scenes/hand-left.toml"), "--set", set, "--model", "raytrace", "--set",
                            "simulation.samples=2000", "--set", "positions={ list = [[5.5, 6.0, 9.0]] }", "--out", out.string(), "--quiet"});
    ASSERT_EQ(s.code, 0) << pose << "\n" << s.err;
    const auto rows = readCsv(out / "measurements.csv");
    ASSERT_GT(rows.size(), 1u);
    const auto col = std::find(rows[0].begin(), rows[0].end(), "power") - rows[0].begin();
    for (std::size_t i = 1; i < rows.size(); ++i) {
      const double p = std::stod(rows[i][std::size_t(col)]);
      EXPECT_TRUE(std::isfinite(p) && p > 0) << pose << " row " << i;
    }
    const fs::path png = scratch() / (std::string("pose-") + pose + ".png");
    const Result r = glint({"render", src("scenes/hand-left.toml"), "--set", set, "--out", png.string(), "--width", "64", "--height", "48"});
    ASSERT_EQ(r.code, 0) << pose << "\n" << r.err;
    EXPECT_GT(fs::file_size(png), 100u);
  }
  const fs::path obj = scratch() / "fist.obj";
  const Result m = glint({"mesh", "hand:left", "--pose", "fist", "--out", obj.string()});
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_CONTAINS(m.out, "mesh: pose fist: 20 joints moved");
  EXPECT_CONTAINS(m.out, "2314 triangles");
  EXPECT_EQ(glint({"mesh", "sphere", "--pose", "fist", "--out", obj.string()}).code, 2);
  EXPECT_EQ(glint({"mesh", "hand:left", "--pose", "wave", "--out", obj.string()}).code, 2);
  const Result bad = glint({"check", src("scenes/hand-left.toml"), "--set", "object.pose={\"thumbtip\"=[1.0,0.0,0.0]}"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_CONTAINS(bad.err, "object.pose names an unknown joint \"thumbtip\"");
}

TEST(Cli, HandPoseStudyCalibrationIsSpecificToThePose) {
  // docs/gap.md, "Hand poses": a calibration made on the open hand localises the open hand to
  // a few mm and a fist several times worse; the study scene takes every named pose.
  const fs::path model = scratch() / "hand-open-model.json";
  const Result c = glint({"calibrate", src("scenes/hand-poses.toml"), "--out", model.string(), "--quiet",
                          "--set", "calibration.samples=20000"});
  ASSERT_EQ(c.code, 0) << c.err;
  auto calibratedRms = [&](const std::string& pose) {
    const fs::path out = scratch() / ("hand-pose-study-" + pose);
    const Result g = glint({"gap", src("scenes/hand-poses.toml"), "--set", "object.pose=\"" + pose + "\"", "--calibrated",
                            model.string(), "--out", out.string(), "--quiet"});
    EXPECT_EQ(g.code, 0) << g.err;
    const auto j = nlohmann::json::parse(slurp(out / "summary.json"));
    for (const auto& e : j["entries"])
      if (e["input"] == "raytrace" && e["model"] == "calibrated") return e["error_m"]["rms"].get<double>();
    ADD_FAILURE() << "no calibrated entry for " << pose;
    return 0.0;
  };
  const double open = calibratedRms("open"), fist = calibratedRms("fist");
  std::cout << "calibrated on the open hand: open " << open * 1e3 << " mm, fist " << fist * 1e3 << " mm\n";
  EXPECT_LT(open, 0.005);
  EXPECT_GT(fist, 3 * open);
}

TEST(Cli, EveryCommandHandlesSeveralObjects) {
  // scenes/ball-and-bezel.toml: a tracked ball and a fixed glossy bezel. Each command runs on
  // it; the bezel's light is in the traced powers (moving the bezel away changes them) and in
  // the picture, and the outputs name it.
  const std::string scene = src("scenes/ball-and-bezel.toml");
  const std::vector<std::string> away = {"--set", "objects[1].position=[200.0,0.0,0.0]"};
  auto with = [](std::vector<std::string> a, const std::vector<std::string>& more) {
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  const Result c = glint({"check", scene});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_CONTAINS(c.out, "tracked object: objects[0]: sphere");
  EXPECT_CONTAINS(c.out, "fixed object: objects[1]: mesh \"meshes/bezel.obj\"");
  EXPECT_CONTAINS(c.out, "material: phong, reflectance 0.5 ([materials.gloss]), exponent 20");
  const fs::path near = scratch() / "bezel-near", far = scratch() / "bezel-far";
  const std::vector<std::string> sim = {"simulate", scene, "--set", "simulation.samples=4000", "--quiet"};
  ASSERT_EQ(glint(with(sim, {"--out", near.string()})).code, 0);
  ASSERT_EQ(glint(with(with(sim, away), {"--out", far.string()})).code, 0);
  const auto a = readCsv(near / "measurements.csv"), b = readCsv(far / "measurements.csv");
  ASSERT_EQ(a.size(), b.size());
  const auto col = std::size_t(std::find(a[0].begin(), a[0].end(), "power") - a[0].begin());
  int brighter = 0;
  for (std::size_t i = 1; i < a.size(); ++i) brighter += std::stod(a[i][col]) > 1.05 * std::stod(b[i][col]);
  EXPECT_GE(brighter, 4) << "the bezel's light reaches the photodiodes";
  // The gap study and the calibration trace both objects; the summary names the fixed one.
  const fs::path gap = scratch() / "bezel-gap";
  const Result g = glint({"gap", scene, "--set", "simulation.samples=2000", "--set", "gap.grid.steps=[2,2,2]", "--out", gap.string(), "--quiet"});
  ASSERT_EQ(g.code, 0) << g.err;
  EXPECT_CONTAINS(slurp(gap / "summary.md"), "sphere (lambert) beside 1 fixed object (objects[1]: mesh (phong))");
  EXPECT_EQ(nlohmann::json::parse(slurp(gap / "summary.json"))["fixed_objects"][0], "objects[1]: mesh (phong)");
  const Result cal = glint({"calibrate", scene, "--set", "calibration.samples=1000", "--set", "calibration.grid.steps=[3,3,2]",
                            "--out", (scratch() / "bezel-model.json").string(), "--quiet"});
  EXPECT_EQ(cal.code, 0) << cal.err;
  // The picture shows the bezel: without it (moved away) the pixels differ.
  const fs::path png1 = scratch() / "bezel.png", png2 = scratch() / "no-bezel.png";
  const std::vector<std::string> render = {"render", scene, "--width", "160", "--height", "120", "--supersample", "1", "--camera",
                                           "eye=6.0,-14.0,12.0 target=6.0,6.0,1.0"};
  ASSERT_EQ(glint(with(render, {"--out", png1.string()})).code, 0);
  ASSERT_EQ(glint(with(with(render, away), {"--out", png2.string()})).code, 0);
  EXPECT_NE(slurp(png1), slurp(png2));
  for (const auto& cmd : std::vector<std::vector<std::string>>{
           {"plot", "irradiance", scene, "--set", "simulation.samples=2000", "--out", (scratch() / "bezel-irr.png").string()},
           {"plot", "layout", scene, "--out", (scratch() / "bezel-layout.png").string()},
           {"layout", "analyze", scene, "--out", (scratch() / "bezel-layout").string()}}) {
    const Result r = glint(cmd);
    EXPECT_EQ(r.code, 0) << cmd[0] << " " << cmd[1] << "\n" << r.err;
  }
}
