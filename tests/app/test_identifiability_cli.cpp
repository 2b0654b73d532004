// Identifiability through the command line (docs/localizers.md): three co-located sensors
// with the gain unknown never give an ok estimate, and every command says why; told the gain,
// the same data give the truth.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <map>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_run.h"

namespace fs = std::filesystem;
using clitest::glint;
using clitest::Result;
using clitest::scratch;
using clitest::slurp;
using clitest::src;

#define EXPECT_CONTAINS(hay, needle) EXPECT_NE(std::string(hay).find(needle), std::string::npos) << (hay)

namespace {

// 000's worked example without F4: three co-located sensors.
fs::path triScene() {
  std::string toml = slurp(src("scenes/mouse4.toml"));
  const std::string f4 = "[[sensors]]\nname = \"F4\"\nposition = [2.0, 9.0, 0.0]\n\n";
  toml.erase(toml.find(f4), f4.size());
  const fs::path p = scratch() / "tri.toml";
  std::ofstream(p) << toml;
  return p;
}

// Rows of a CSV with RFC 4180 quotes, as maps from the header's names.
std::vector<std::map<std::string, std::string>> readCsvRows(const fs::path& p) {
  std::ifstream in(p);
  auto split = [](const std::string& line) {
    std::vector<std::string> f;
    std::string cur;
    bool q = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (q && c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') q = !q;
      else if (c == ',' && !q) f.push_back(cur), cur.clear();
      else cur += c;
    }
    f.push_back(cur);
    return f;
  };
  std::string line;
  std::getline(in, line);
  const auto head = split(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const auto f = split(line);
    std::map<std::string, std::string> m;
    for (std::size_t i = 0; i < head.size() && i < f.size(); ++i) m[head[i]] = f[i];
    rows.push_back(m);
  }
  return rows;
}

}  // namespace

TEST(CliIdentifiability, LocalizeSaysUnidentifiableUntilTheGainIsKnown) {
  const fs::path scene = triScene(), sim = scratch() / "tri_sim";
  ASSERT_EQ(glint({"simulate", scene.string(), "--set", "positions.grid={min=[4.0,4.0,2.5],max=[7.0,8.0,5.5],steps=[2,3,2]}",
                   "--out", sim.string()}).code, 0);
  const fs::path est = scratch() / "tri_est.csv";
  const Result r = glint({"localize", scene.string(), "--measurements", (sim / "measurements.csv").string(), "--out", est.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const auto& row : readCsvRows(est)) {
    EXPECT_TRUE(row.at("status") == "unidentifiable" || row.at("status") == "insufficient") << row.at("method") << " " << row.at("status");
    if (row.at("method") == "ml") {
      EXPECT_EQ(row.at("status"), "unidentifiable");
    }
  }
  const Result k = glint({"localize", scene.string(), "--measurements", (sim / "measurements.csv").string(), "--gain", "known",
                          "--methods", "ml", "--out", est.string()});
  ASSERT_EQ(k.code, 0) << k.err;
  const auto rows = readCsvRows(est);
  ASSERT_EQ(rows.size(), 12u);
  for (const auto& row : rows) {
    ASSERT_EQ(row.at("status"), "ok");
    EXPECT_LT(std::stod(row.at("error")), 1e-9);
  }
  EXPECT_EQ(glint({"localize", scene.string(), "--measurements", (sim / "measurements.csv").string(), "--gain", "kown", "--out",
                   est.string()}).code, 2);
}

TEST(CliIdentifiability, CheckAndLayoutAnalyzeSayWhy) {
  const fs::path scene = triScene();
  const Result c = glint({"check", scene.string()});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_CONTAINS(c.out, "gain unknown: NOT identifiable: 3 co-located sensors with unknown gain: a curve of solutions, 000 Section VIII");
  EXPECT_CONTAINS(c.out, "gain known: identifiable");
  const Result m = glint({"check", src("scenes/mouse4.toml")});
  EXPECT_CONTAINS(m.out, "gain unknown: identifiable (120 positions checked");
  // A square of co-located sensors is concyclic: not identifiable with the gain unknown.
  const Result sq = glint({"check", src("scenes/mouse4.toml"), "--set", "sensors[0].position=[2.0,2.0,0.0]", "--set",
                           "sensors[1].position=[9.0,2.0,0.0]", "--set", "sensors[2].position=[9.0,9.0,0.0]", "--set",
                           "sensors[3].position=[2.0,9.0,0.0]"});
  EXPECT_CONTAINS(sq.out, "gain unknown: NOT identifiable: concyclic sensors with unknown gain");

  const fs::path out = scratch() / "tri_layout";
  const Result l = glint({"layout", "analyze", scene.string(), "--out", out.string()});
  ASSERT_EQ(l.code, 0) << l.err;
  EXPECT_CONTAINS(l.err, "with the gain unknown, positions are NOT identifiable");
  const auto js = nlohmann::json::parse(slurp(out / "analysis.json"));
  EXPECT_FALSE(js["identifiability"]["gain_unknown"]["identifiable"].get<bool>());
  EXPECT_EQ(js["identifiability"]["gain_unknown"]["reason"], "3 co-located sensors with unknown gain: a curve of solutions, 000 Section VIII");
  EXPECT_TRUE(js["identifiability"]["gain_known"]["identifiable"].get<bool>());
  EXPECT_TRUE(js["min_curve_angle_deg"].is_null());  // one triangle: no two curves
  // GDOP does not depend on the gain: given at every position although the CRLB is not.
  for (const auto& row : readCsvRows(out / "layout.csv")) {
    EXPECT_TRUE(row.at("crlb_sqrt_trace_m").empty());
    EXPECT_FALSE(row.at("gdop").empty());
  }
}

TEST(CliIdentifiability, CrlbWritesGdopAndWhyTheBoundIsMissing) {
  const fs::path scene = triScene(), out = scratch() / "tri_crlb.csv";
  ASSERT_EQ(glint({"crlb", scene.string(), "--out", out.string()}).code, 0);
  const auto rows = readCsvRows(out);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_TRUE(rows[0].at("sqrt_trace").empty());
  EXPECT_GT(std::stod(rows[0].at("gdop")), 0);
  EXPECT_EQ(rows[0].at("note"), "singular Fisher matrix: 3 co-located sensors with unknown gain: a curve of solutions, 000 Section VIII");
  ASSERT_EQ(glint({"crlb", scene.string(), "--gain", "known", "--out", out.string()}).code, 0);
  const auto known = readCsvRows(out);
  EXPECT_FALSE(known[0].at("sqrt_trace").empty());
  EXPECT_EQ(known[0].at("gdop"), rows[0].at("gdop"));
  EXPECT_TRUE(known[0].at("note").empty());
}

TEST(CliIdentifiability, LayoutOptimizeRefusesAnInfiniteObjective) {
  const fs::path scene = triScene(), out = scratch() / "tri_opt.toml";
  const Result r = glint({"layout", "optimize", scene.string(), "--board", "0,0;12,0;12,12;0,12", "--restarts", "1",
                          "--max-evaluations", "20", "--out", out.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_CONTAINS(r.err, "--objective crlb-worst is infinite for the starting layout");
  EXPECT_CONTAINS(r.err, "3 co-located sensors");
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliIdentifiability, GapAndCalibrateTakeTheGain) {
  const fs::path scene = triScene(), gu = scratch() / "tri_gap_u", gk = scratch() / "tri_gap_k";
  const Result u = glint({"gap", scene.string(), "--methods", "ml", "--samples", "500", "--quiet", "--out", gu.string()});
  ASSERT_EQ(u.code, 0) << u.err;
  EXPECT_CONTAINS(u.err, "NOT identifiable");
  EXPECT_CONTAINS(slurp(gu / "summary.md"), "| ideal | sum | ml | 0% | unidentifiable |");
  const auto ju = nlohmann::json::parse(slurp(gu / "summary.json"));
  EXPECT_EQ(ju["gain"], "unknown");
  EXPECT_EQ(ju["entries"][0]["statuses"]["unidentifiable"], 120);
  const Result k = glint({"gap", scene.string(), "--methods", "ml", "--samples", "500", "--quiet", "--gain", "known", "--out", gk.string()});
  ASSERT_EQ(k.code, 0) << k.err;
  const auto jk = nlohmann::json::parse(slurp(gk / "summary.json"));
  EXPECT_EQ(jk["gain"], "known");
  EXPECT_EQ(jk["given_gain"]["ideal"]["sum"], 1.0);
  EXPECT_EQ(jk["entries"][0]["input"], "ideal");
  EXPECT_EQ(jk["entries"][0]["ok_fraction"], 1.0);
  EXPECT_LT(jk["entries"][0]["error_m"]["max"].get<double>(), 1e-9);
  EXPECT_EQ(glint({"gap", scene.string(), "--gain", "-1", "--out", (scratch() / "tri_gap_bad").string()}).code, 2);
  EXPECT_FALSE(fs::exists(scratch() / "tri_gap_bad"));

  // A model calibrated with the gain known localises ray-traced readings of the three sensors.
  const fs::path model = scratch() / "tri_model.json", sim = scratch() / "tri_rt";
  ASSERT_EQ(glint({"calibrate", scene.string(), "--gain", "known", "--samples", "2000", "--quiet", "--out", model.string()}).code, 0);
  EXPECT_EQ(nlohmann::json::parse(slurp(model))["gain"], "known");
  ASSERT_EQ(glint({"simulate", scene.string(), "--set", "simulation.model=\"raytrace\"", "--set", "simulation.samples=2000", "--set",
                   "object.position=[5.0,6.0,4.0]", "--out", sim.string()}).code, 0);
  const fs::path est = scratch() / "tri_cal.csv";
  ASSERT_EQ(glint({"localize", scene.string(), "--measurements", (sim / "measurements.csv").string(), "--model", model.string(),
                   "--out", est.string()}).code, 0);
  auto rows = readCsvRows(est);
  ASSERT_EQ(rows.at(0).at("status"), "ok");
  EXPECT_LT(std::stod(rows[0].at("error")), 1e-3);
  // Told the gain is unknown after all, the calibrated localiser says the layout cannot do it.
  ASSERT_EQ(glint({"localize", scene.string(), "--measurements", (sim / "measurements.csv").string(), "--model", model.string(),
                   "--gain", "unknown", "--out", est.string()}).code, 0);
  EXPECT_EQ(readCsvRows(est).at(0).at("status"), "unidentifiable");
  EXPECT_EQ(glint({"calibrate", scene.string(), "--gain", "2", "--out", model.string()}).code, 2);
}

// docs/measurements.md, "From a real board to positions": the shipped recorded file is what
// scripts/make-recorded.py makes, and the walkthrough's commands localise it.
TEST(CliRecorded, TheBoardWalkthroughRunsAsDocumented) {
  const fs::path again = scratch() / "recorded.csv";
  const std::string cmd = "python3 " + src("scripts/make-recorded.py") + " " + GLINT_EXE + " " + again.string() + " >/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(slurp(again), slurp(src("scenes/recorded/mouse4-board.csv")));
  const std::string scene = src("scenes/mouse4-board.toml"), file = src("scenes/recorded/mouse4-board.csv");
  const fs::path model = scratch() / "board-model.json", est = scratch() / "board-positions.csv";
  ASSERT_EQ(glint({"calibrate", scene, "--samples", "10000", "--quiet", "--out", model.string()}).code, 0);
  const Result r = glint({"localize", scene, "--measurements", file, "--model", model.string(), "--out", est.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "localize: 4 saturated readings left out");
  EXPECT_CONTAINS(r.out, "8 positions x 1 methods, 8 of 8 ok");
  EXPECT_EQ(slurp(est).substr(0, slurp(est).find('\n')), "position,method,status,x,y,z,scale,residual");
  // The positions the readings were made at (the scene's [positions] grid).
  const Result sim = glint({"simulate", scene, "--set", "simulation.model=\"ideal-sum\"", "--out", (scratch() / "board-sim").string()});
  ASSERT_EQ(sim.code, 0);
  std::map<std::string, std::array<double, 3>> truth;
  for (const auto& row : readCsvRows(scratch() / "board-sim" / "measurements.csv"))
    truth[row.at("position")] = {std::stod(row.at("x")), std::stod(row.at("y")), std::stod(row.at("z"))};
  for (const auto& row : readCsvRows(est)) {
    ASSERT_EQ(row.at("status"), "ok");
    const auto& t = truth.at(row.at("position"));
    const double dx = std::stod(row.at("x")) - t[0], dy = std::stod(row.at("y")) - t[1], dz = std::stod(row.at("z")) - t[2];
    EXPECT_LT(std::sqrt(dx * dx + dy * dy + dz * dz), 5e-3) << row.at("position");
  }
}
