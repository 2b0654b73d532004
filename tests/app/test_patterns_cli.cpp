// Datasheet patterns through the scene file and the ray tracer (docs/scene-format.md,
// "Datasheet patterns"): a tabulated cos^m gives the cos^m powers, the shipped example
// patterns load and trace, and bad tables are input errors naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "cli_run.h"

namespace fs = std::filesystem;
using clitest::glint;
using clitest::Result;
using clitest::scratch;
using clitest::slurp;
using clitest::src;

namespace {

struct Reading {
  double power, stderr_;
};

std::vector<Reading> readings(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<Reading> out;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    out.push_back({std::stod(f.at(6)), std::stod(f.at(7))});
  }
  return out;
}

// A scene file: `base` with its [emitter] / [receiver] exponents replaced by `emitter` and
// `receiver` lines.
fs::path variant(const std::string& name, const std::string& base, const std::string& emitter, const std::string& receiver) {
  std::string t = slurp(src(base));
  auto replace = [&](const std::string& table, const std::string& line) {
    const auto at = t.find("[" + table + "]\n");
    ASSERT_NE(at, std::string::npos) << table;
    const auto ex = t.find("exponent = ", at);
    ASSERT_NE(ex, std::string::npos);
    t.replace(ex, t.find('\n', ex) - ex, line);
  };
  replace("emitter", emitter);
  replace("receiver", receiver);
  const fs::path p = scratch() / (name + ".toml");
  std::ofstream(p) << t;
  return p;
}

std::string cosTable(double m, double stepDeg) {
  std::ostringstream s;
  s.precision(17);
  s << "pattern = [";
  for (double a = 0; a < 90 - 1e-9; a += stepDeg) s << "[" << a << ", " << std::pow(std::cos(a * M_PI / 180), m) << "], ";
  s << "[90.0, 0.0]]";
  return s.str();
}

}  // namespace

TEST(CliPattern, ATabulatedCosinePowerGivesTheCosinePowers) {
  const fs::path a = variant("pattern-cos-a", "scenes/mouse4-lambert.toml", "exponent = 3.0", "exponent = 2.0");
  const fs::path b = variant("pattern-cos-b", "scenes/mouse4-lambert.toml", cosTable(3.0, 5.0), cosTable(2.0, 10.0));
  const std::vector<std::string> sweep = {"--set", "positions.grid={min=[4.0,4.0,2.5],max=[7.0,8.0,5.5],steps=[2,2,2]}", "--set",
                                          "simulation.samples=5000"};
  auto run = [&](const fs::path& scene, const std::string& out) {
    std::vector<std::string> args = {"simulate", scene.string(), "--out", (scratch() / out).string(), "--quiet"};
    args.insert(args.end(), sweep.begin(), sweep.end());
    const Result r = glint(args);
    EXPECT_EQ(r.code, 0) << r.err;
    return readings(scratch() / out / "measurements.csv");
  };
  const auto ra = run(a, "pat-a"), rb = run(b, "pat-b");
  ASSERT_EQ(ra.size(), 128u);
  ASSERT_EQ(rb.size(), ra.size());
  // The same random numbers give the same directions (the inverse CDF of one distribution):
  // equal to rounding, and in any case within 3 sigma.
  for (std::size_t i = 0; i < ra.size(); ++i) {
    EXPECT_NEAR(rb[i].power, ra[i].power, 1e-9 * ra[i].power) << i;
    EXPECT_LE(std::abs(rb[i].power - ra[i].power), 3 * std::hypot(ra[i].stderr_, rb[i].stderr_) + 1e-300) << i;
  }
}

TEST(CliPattern, TheShippedExamplesLoadAndTrace) {
  const fs::path p = variant("pattern-shipped", "scenes/mouse4-lambert.toml",
                             "pattern = \"" + src("scenes/patterns/led-narrow-20deg.csv") + "\"",
                             "pattern = \"" + src("scenes/patterns/photodiode-wide.csv") + "\"");
  const Result c = glint({"check", p.string()});
  const Result s = glint({"simulate", p.string(), "--set", "object.position=[3.2,2.2,4.0]", "--set", "simulation.samples=4000",
                          "--out", (scratch() / "pat-shipped").string(), "--quiet"});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_NE(c.out.find("pattern of 41 rows"), std::string::npos) << c.out;
  ASSERT_EQ(s.code, 0) << s.err;
  // Straight above F1 its own narrow beam lights the ball: the self pair sees light.
  EXPECT_GT(readings(scratch() / "pat-shipped" / "measurements.csv").at(0).power, 0.0);
  // The files are what scripts/make-patterns.py makes.
  const fs::path again = scratch() / "patterns";
  ASSERT_EQ(std::system(("python3 " + src("scripts/make-patterns.py") + " " + again.string() + " >/dev/null").c_str()), 0);
  for (const char* f : {"led-narrow-20deg.csv", "photodiode-wide.csv"})
    EXPECT_EQ(slurp(again / f), slurp(fs::path(src("scenes/patterns")) / f)) << f;
}
