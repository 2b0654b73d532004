// glint::studies: the journal, the sweep runner and its resume, the run fingerprint, the
// in-memory simulation against the files of the command line, batch localisation.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "glint/localizer/registry.h"
#include "glint/optics/error.h"
#include "glint/raytrace/sweep.h"
#include "glint/scenes/scene_parser.h"
#include "glint/optics/ideal.h"
#include "glint/optics/noise.h"
#include "glint/studies/array.h"
#include "glint/studies/calibrate.h"
#include "glint/studies/files.h"
#include "glint/studies/gap.h"
#include "glint/studies/journal.h"
#include "glint/studies/layout.h"
#include "glint/studies/layout_opt.h"
#include "glint/studies/pictures.h"
#include "glint/studies/localize.h"
#include "glint/studies/simulate.h"
#include "glint/studies/sweep.h"

namespace fs = std::filesystem;
using namespace glint;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("glint_test_studies_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

std::string src(const std::string& rel) { return std::string(GLINT_SOURCE_DIR) + "/" + rel; }

}  // namespace

TEST(Journal, KeepsVerifiedRecordsAndDropsACutOne) {
  const fs::path j = scratch("journal") / "run.journal";
  {
    studies::Journal w(j.string(), "run A", false);
    w.append("first");
    w.append(std::string("se\ncond\0x", 9));  // payloads are bytes: newlines and NULs too
    w.append("third");
  }
  const std::string whole = slurp(j);
  {
    studies::Journal r(j.string(), "run A", true);
    ASSERT_TRUE(r.resumed());
    ASSERT_EQ(r.payloads().size(), 3u);
    EXPECT_EQ(r.payloads()[1], std::string("se\ncond\0x", 9));
  }
  // Cut inside the third record (a kill mid-write): two records survive, and the file is
  // truncated after the second, so the next record does not join the cut one.
  spit(j, whole.substr(0, whole.size() - 3));
  {
    studies::Journal r(j.string(), "run A", true);
    EXPECT_EQ(r.payloads().size(), 2u);
    r.append("third again");
  }
  // Cut twice: the second cut lands in the record appended after the first.
  std::string again = slurp(j);
  spit(j, again.substr(0, again.size() - 5));
  {
    studies::Journal r(j.string(), "run A", true);
    ASSERT_EQ(r.payloads().size(), 2u);
    r.append("third at last");
  }
  {
    studies::Journal r(j.string(), "run A", true);
    ASSERT_EQ(r.payloads().size(), 3u);
    EXPECT_EQ(r.payloads()[2], "third at last");
  }
  // One flipped byte in a payload ends the trusted part there.
  std::string bytes = slurp(j);
  bytes[bytes.find("first")] = 'F';
  spit(j, bytes);
  EXPECT_EQ(studies::Journal(j.string(), "run A", true).payloads().size(), 0u);
  // A journal cut inside its head (a run killed, or out of space, while writing it) holds
  // nothing: resuming starts it afresh instead of calling it another run's.
  const std::string head = slurp(j).substr(0, std::string("glint-journal 2\nrun A\n").size());
  for (const std::size_t cut : {std::size_t(0), std::size_t(5), head.size() - 1}) {
    spit(j, head.substr(0, cut));
    studies::Journal r(j.string(), "run A", true);
    EXPECT_FALSE(r.resumed()) << cut;
    EXPECT_EQ(r.payloads().size(), 0u) << cut;
    r.append("first");
    EXPECT_EQ(slurp(j).substr(0, head.size()), head) << cut;
  }
  EXPECT_EQ(studies::Journal(j.string(), "run A", true).payloads().size(), 1u);
  // Another run's journal is an input error naming the file.
  try {
    studies::Journal r(j.string(), "run B", true);
    FAIL() << "accepted another run's journal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.journal: written by another run"), std::string::npos) << e.what();
  }
}

namespace {
// A sink of text blocks, for the runner's contract.
struct TextSink : studies::SweepSink {
  std::vector<std::string> got;
  std::size_t restored = 0;
  std::size_t restore(const std::vector<std::string>& payloads) override {
    got = payloads;
    restored = payloads.size();
    return payloads.size();
  }
  void begin(std::size_t firstBlock) override { got.resize(firstBlock); }
  std::string consume(std::size_t b, const std::string& bytes) override {
    EXPECT_EQ(b, got.size());
    got.push_back(bytes);
    return bytes;
  }
};
}  // namespace

// The lock file lives as long as its lock: removed when the last nested lock of the process
// ends, kept when it is no longer the file locked (removed by hand and made anew meanwhile),
// and a failed run (discard) removes only a lock file it created.
TEST(OutputLock, TheLockFileGoesWithTheLock) {
  const fs::path d = scratch("lock");
  const fs::path lockFile = d / ".glint.lock";
  {
    studies::OutputLock outer = studies::OutputLock::folder(d.string());
    ASSERT_TRUE(fs::exists(lockFile));
    { studies::OutputLock inner = studies::OutputLock::folder(d.string()); }
    EXPECT_TRUE(fs::exists(lockFile)) << "a nested lock's end keeps the outer one's file";
  }
  EXPECT_FALSE(fs::exists(lockFile));
  {
    studies::OutputLock l = studies::OutputLock::folder(d.string());
    fs::remove(lockFile);
    std::ofstream(lockFile) << "another run's\n";
  }
  EXPECT_TRUE(fs::exists(lockFile)) << "not the file that was locked: left to its owner";
  {
    studies::OutputLock l = studies::OutputLock::folder(d.string());  // the existing file, not created
    l.discard();
  }
  EXPECT_TRUE(fs::exists(lockFile)) << "a failed run leaves a lock file it found";
  fs::remove(lockFile);
  {
    studies::OutputLock l = studies::OutputLock::folder(d.string());
    l.discard();
  }
  EXPECT_FALSE(fs::exists(lockFile)) << "a failed run removes the lock file it created";
  {
    studies::OutputLock l = studies::OutputLock::file((d / "model.json").string());
    EXPECT_TRUE(fs::exists(d / ".model.json.glint.lock"));
  }
  EXPECT_FALSE(fs::exists(d / ".model.json.glint.lock"));
}

TEST(Sweep, AnInterruptedRunResumesFromItsLastVerifiedBlock) {
  const fs::path dir = scratch("sweep");
  studies::SweepPlan plan;
  plan.total = 10, plan.block = 3, plan.journal = (dir / "s.journal").string(), plan.fingerprint = "test";
  std::vector<std::size_t> computed;
  auto work = [&](std::size_t first, std::size_t count) {
    computed.push_back(first);
    if (first == 6 && computed.size() == 3) throw std::runtime_error("killed");
    return std::to_string(first) + "+" + std::to_string(count);
  };
  {
    TextSink sink;
    studies::Sweep s(plan);
    EXPECT_THROW(s.run(work, sink), std::runtime_error);
  }
  computed.clear();
  plan.resume = true;
  TextSink sink;
  studies::Sweep s(plan);
  s.run(work, sink);
  EXPECT_EQ(sink.restored, 2u);
  EXPECT_EQ(computed, (std::vector<std::size_t>{6, 9}));
  EXPECT_EQ(sink.got, (std::vector<std::string>{"0+3", "3+3", "6+3", "9+1"}));
  s.finish();
  EXPECT_FALSE(fs::exists(plan.journal));
}

TEST(Sweep, TheFingerprintCoversTheMeshFileBytes) {
  const fs::path dir = scratch("fingerprint");
  spit(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  spit(dir / "scene.toml", slurp(src("scenes/mouse4.toml")));
  const std::vector<std::string> mesh = {"object.shape=\"mesh\"", "object.mesh=\"tri.obj\""};
  const std::string before = studies::sceneFingerprint(scenes::parseSceneFile((dir / "scene.toml").string(), mesh));
  spit(dir / "tri.obj", "v 0 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string after = studies::sceneFingerprint(scenes::parseSceneFile((dir / "scene.toml").string(), mesh));
  EXPECT_NE(before, after) << "a changed mesh would resume stale blocks";
  EXPECT_NE(before.find(studies::sha256Hex(slurp(dir / "scene.toml"))), std::string::npos);
}

TEST(Sweep, TheFingerprintCoversFixedMeshesAndMeasuredTables) {
  // The other files a scene reads: a fixed object's mesh and a measured BRDF table (here a
  // fixed object's material), each changed in place under an unchanged scene file.
  const fs::path dir = scratch("fingerprint-files");
  spit(dir / "plate.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  spit(dir / "skin.csv", slurp(src("scenes/brdf/phong-k10.csv")));
  spit(dir / "scene.toml", slurp(src("scenes/ball-and-bezel.toml")));
  const std::vector<std::string> set = {"objects[1].mesh=\"plate.obj\"", "materials.gloss={model=\"measured\",file=\"skin.csv\"}"};
  auto fp = [&] { return studies::sceneFingerprint(scenes::parseSceneFile((dir / "scene.toml").string(), set)); };
  const std::string before = fp();
  spit(dir / "plate.obj", "v 0 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string moved = fp();
  EXPECT_NE(before, moved) << "a changed fixed mesh would resume stale blocks";
  std::string table = slurp(dir / "skin.csv");
  const std::size_t last = table.find_last_of("0123456789");
  table[last] = table[last] == '9' ? '8' : char(table[last] + 1);  // one value a little off
  spit(dir / "skin.csv", table);
  EXPECT_NE(moved, fp()) << "a changed BRDF table would resume stale blocks";
}

// The simulation in memory, written as CSV, is the file the command line streams; a run
// stopped after two blocks and resumed writes the same bytes, and a corrupted block of the
// partial file is recomputed, not trusted.
TEST(Simulate, InMemoryFileAndResumedRunsGiveTheSameBytes) {
  const fs::path dir = scratch("simulate");
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4-lambert.toml"),
      {"positions.grid={ min = [3.0, 3.0, 2.0], max = [8.0, 9.0, 6.0], steps = [3, 3, 2] }", "simulation.samples=2000"});
  studies::SimulateOptions o;
  o.model = scenes::SimulationModel::Raytrace;
  o.threads = 2;
  const studies::SimulationResult mem = studies::simulate(d, o);
  ASSERT_TRUE(mem.measured.has_value()) << "the scene has [noise]";
  const std::string csv = studies::measurementsCsv(d, mem);
  studies::simulateToFolder(d, o, {(dir / "full").string(), false, 0, {}});
  EXPECT_EQ(slurp(dir / "full" / "measurements.csv"), csv);
  EXPECT_GT(mem.budget.emitted, 0);
  EXPECT_LT(mem.budget.closure(), 1e-9);

  const fs::path cut = dir / "cut";
  studies::SimulateOptions stop = o;
  stop.progress = [](std::size_t done, std::size_t) {
    if (done >= 8) throw std::runtime_error("stopped");
  };
  EXPECT_THROW(studies::simulateToFolder(d, stop, {cut.string(), false, 0, {}}), std::runtime_error);
  ASSERT_TRUE(fs::exists(cut / "measurements.csv.partial"));
  EXPECT_FALSE(fs::exists(cut / "measurements.csv"));
  // Flip one digit in the second block of the partial file: that block must be traced again.
  std::string partial = slurp(cut / "measurements.csv.partial");
  const std::size_t pos = partial.find("\n4,") + 10;
  partial[pos] = partial[pos] == '1' ? '2' : '1';
  spit(cut / "measurements.csv.partial", partial);
  std::vector<std::string> notices;
  studies::simulateToFolder(d, o, {cut.string(), true, 0, [&](const std::string& s) { notices.push_back(s); }});
  EXPECT_EQ(slurp(cut / "measurements.csv"), csv);
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("resume: 1 of 5 blocks"), std::string::npos) << notices[0];
  EXPECT_FALSE(fs::exists(cut / "measurements.csv.journal"));
}

// Positions where no receiver sees light are counted in meta.json (and by the in-memory
// result), across a stopped and resumed run too. Reference: with 30-degree cones, a ball
// whose every point is more than 30 degrees off every sensor's axis cannot be lit, and the
// ball straight above F1 is (its mirror glint sends F1's light back to F1).
TEST(Simulate, DarkPositionsAreCountedAcrossAResume) {
  const fs::path dir = scratch("simulate-dark");
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4.toml"), {"emitter.cutoff_deg=30.0", "receiver.cutoff_deg=30.0", "simulation.samples=500",
                                  "positions.grid={ min = [-40.0, 2.0, 3.0], max = [3.0, 2.0, 5.0], steps = [9, 1, 3] }"});
  studies::SimulateOptions o;
  o.model = scenes::SimulationModel::Raytrace;
  const studies::SimulationResult mem = studies::simulate(d, o);
  const studies::DarkPositions dark = studies::darkPositions(mem.power);
  const double radius = 0.005, cutoff = 30.0 * M_PI / 180.0;
  std::size_t provablyDark = 0;
  for (std::size_t i = 0; i < d.positions.size(); ++i) {
    const Vec3 p = d.positions.at(i);
    bool outside = true;
    for (const auto& sensor : d.sensors) {
      const Vec3 v = p - sensor.position_m;
      const double off = std::acos(v.normalized().dot(sensor.normal)) - std::asin(radius / v.norm());
      outside = outside && off > cutoff;
    }
    provablyDark += outside;
    if (outside) {
      for (Eigen::Index k = 0; k < mem.power.cols(); ++k) EXPECT_EQ(mem.power(Eigen::Index(i), k), 0.0) << "position " << i;
    }
  }
  ASSERT_GE(provablyDark, 10u);
  EXPECT_GE(dark.count, provablyDark);
  EXPECT_LT(dark.count, d.positions.size());  // the ball above F1 (x = 3 cm) is lit
  EXPECT_EQ(dark.first, 0u);
  studies::SimulateOptions stop = o;
  stop.progress = [](std::size_t done, std::size_t) {
    if (done >= 8) throw std::runtime_error("stopped");
  };
  EXPECT_THROW(studies::simulateToFolder(d, stop, {(dir / "cut").string(), false, 0, {}}), std::runtime_error);
  std::vector<std::string> notices;
  const studies::SimulateSummary s =
      studies::simulateToFolder(d, o, {(dir / "cut").string(), true, 0, [&](const std::string& n) { notices.push_back(n); }});
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("resume: "), std::string::npos) << notices[0];
  EXPECT_EQ(s.dark.count, dark.count);
  EXPECT_EQ(s.dark.first, dark.first);
  const auto meta = nlohmann::json::parse(slurp(dir / "cut" / "meta.json"));
  EXPECT_EQ(meta["dark_positions"]["count"].get<std::size_t>(), dark.count);
  EXPECT_EQ(meta["dark_positions"]["first"].get<std::size_t>(), dark.first);
  const std::string sentence = studies::darkPositionsSentence(d, dark, d.positions.size(), d.positions.at(dark.first));
  EXPECT_NE(sentence.find(std::to_string(dark.count) + " of 27 sweep positions leave every receiver dark"), std::string::npos) << sentence;
  EXPECT_NE(sentence.find("position 0 at (-40, 2, 3) cm"), std::string::npos) << sentence;
}

TEST(Localize, ArraysAndMeasurementFilesGiveTheSameEstimates) {
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4.toml"), {"positions.grid={ min = [2.0, 2.0, 1.0], max = [9.0, 9.0, 6.0], steps = [4, 4, 3] }"});
  const studies::SimulationResult r = studies::simulate(d, {});
  const localizer::Array a = studies::arrayOf(d);
  const localizer::MeasurementSet set = localizer::readMeasurementText(studies::measurementsCsv(d, r), "m.csv", a);
  studies::LocalizeOptions o;
  o.threads = 3;
  const studies::LocalizeResult fromFile = studies::localizeSet(a, set, o);
  // The file's readings (15 significant digits) as arrays.
  const std::size_t n2 = a.size() * a.size();
  Eigen::MatrixXd power(Eigen::Index(set.data.size()), Eigen::Index(n2)), se(power.rows(), power.cols());
  for (std::size_t i = 0; i < set.data.size(); ++i)
    for (std::size_t k = 0; k < n2; ++k) {
      power(Eigen::Index(i), Eigen::Index(k)) = set.data[i].power(Eigen::Index(k / a.size()), Eigen::Index(k % a.size()));
      se(Eigen::Index(i), Eigen::Index(k)) = set.data[i].stderr_(Eigen::Index(k / a.size()), Eigen::Index(k % a.size()));
    }
  studies::LocalizeResult fromArrays = studies::localizeArrays(a, power, &se, o);
  fromArrays.truth = fromFile.truth;  // arrays carry no truth
  EXPECT_EQ(studies::estimatesCsv(fromArrays), studies::estimatesCsv(fromFile));
  for (const auto& e : fromFile.estimates) EXPECT_EQ(e.status, localizer::Status::Ok);
}

// `--noise scene`: each reading's standard error is the [noise] model's sigma at the reading
// (the shot and read noise formula written out here) in quadrature with its stderr. On exact
// ideal-sum powers read through that noise, ml under the sum law then has a chi^2 minimum, so
// its fitP is uniform on [0, 1] (Kolmogorov-Smirnov at the 1 % level); weighted by the stderr
// column alone (0 for exact powers) it falls back to the 1 % default and has no fitP.
TEST(Localize, SceneNoiseWeighsEachReadingByItsNoise) {
  // A gain that puts the readings ~100 read-and-shot sigmas above the noise (about 1 %).
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4-lambert.toml"),
      {"positions.grid={ min = [3.0, 3.0, 2.5], max = [8.0, 9.0, 6.0], steps = [8, 8, 4] }", "simulation.gain=5e-11"});
  ASSERT_TRUE(d.noise.has_value());
  studies::SimulateOptions so;
  so.model = scenes::SimulationModel::IdealSum;
  const studies::SimulationResult sim = studies::simulate(d, so);
  const localizer::Array a = studies::arrayOf(d);
  const std::size_t n = a.size();
  localizer::MeasurementSet set = localizer::readMeasurementText(studies::measurementsCsv(d, sim), "m.csv", a, "measured");
  ASSERT_EQ(set.data.size(), 256u);
  const localizer::MeasurementSet unweighted = set;
  studies::weighBySceneNoise(d, set);
  const optics::NoiseModel& nm = *d.noise;
  double relNoise = 0;
  for (const localizer::Measurements& m : set.data)
    for (std::size_t k = 0; k < n * n; ++k) {
      const double P = m.power(Eigen::Index(k / n), Eigen::Index(k % n));
      if (!std::isfinite(P)) continue;
      const auto& rec = d.sensors[k % n].receiver;
      const double q = optics::kElementaryCharge_C, t = nm.integrationTime_s, R = nm.photodiodeResponsivity_A_W;
      const double electrons = R * (P / rec.responsivity_A_W() + nm.ambientIrradiance_W_m2 * rec.area_m2()) * t / q + nm.darkCurrent_A * t / q;
      const double written = std::sqrt(electrons + nm.readNoise_e * nm.readNoise_e) * q / (R * t) * rec.responsivity_A_W();
      EXPECT_NEAR(m.stderr_(Eigen::Index(k / n), Eigen::Index(k % n)), written, 1e-12 * written);
      relNoise = std::max(relNoise, written / P);
    }
  EXPECT_GT(relNoise, 1e-3) << "the test needs noise well above the solver's tolerance";
  EXPECT_LT(relNoise, 0.1);
  EXPECT_DOUBLE_EQ(studies::sceneNoiseSigma(d, 0, 1e-9, 3e-11), std::hypot(3e-11, studies::sceneNoiseSigma(d, 0, 1e-9, 0)));
  EXPECT_EQ(studies::sceneNoiseSigma(d, 0, -1e-9, std::nan("")), studies::sceneNoiseSigma(d, 0, 0.0, 0.0)) << "a negative reading counts as 0";

  studies::LocalizeOptions o;
  o.methods = {localizer::findMethod("ml")};
  std::vector<double> p;
  for (const localizer::Estimate& e : studies::localizeSet(a, set, o).estimates) {
    ASSERT_EQ(e.status, localizer::Status::Ok);
    p.push_back(e.fitP);
  }
  std::sort(p.begin(), p.end());
  double ks = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    ks = std::max({ks, std::abs(p[i] - double(i) / double(p.size())), std::abs(p[i] - double(i + 1) / double(p.size()))});
  EXPECT_LT(ks, 1.63 / std::sqrt(double(p.size()))) << "fitP is not uniform: KS distance " << ks;
  for (const localizer::Estimate& e : studies::localizeSet(a, unweighted, o).estimates) EXPECT_TRUE(std::isnan(e.fitP));

  EXPECT_TRUE(studies::parseNoiseChoice("--noise", "scene", d).scene);
  EXPECT_DOUBLE_EQ(studies::parseNoiseChoice("--noise", "rel=0.02", d).model->rel, 0.02);
  const scenes::SceneDesc quiet = scenes::parseSceneFile(src("scenes/mouse4.toml"));
  try {
    studies::parseNoiseChoice("--noise", "scene", quiet);
    ADD_FAILURE() << "no [noise] table, no scene noise";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("has no [noise] table"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("mouse4.toml"), std::string::npos) << e.what();
  }
  EXPECT_THROW(studies::parseNoiseChoice("--noise", "shot", d), InputError);
}

// estimates.csv written piece by piece: the pieces in order are the whole file for any thread
// count (several blocks of 4096 positions, the last one short), and a failing writer stops it.
TEST(Localize, EstimatesAreWrittenInOrderForAnyThreadCount) {
  studies::LocalizeResult r;
  r.methods = {"a", "b"};
  const std::size_t count = 3 * 4096 + 17;
  r.truth.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    r.positions.push_back(2 * i + 1);
    r.truth[i] = Vec3(0.001 * double(i), 0.5, 0.25);
    for (int k = 0; k < 2; ++k) {
      localizer::Estimate e;
      e.status = (i + std::size_t(k)) % 7 == 0 ? localizer::Status::Failed : localizer::Status::Ok;
      e.position = Vec3(0.001 * double(i) + 1e-7 * k, 0.5, 0.25 + 1e-9 * double(i));
      e.scale = 1.0 + double(i), e.residual = 1e-3 * double(k);
      r.estimates.push_back(e);
    }
  }
  // The reference: one row after the other, formatted here.
  std::string expected = "position,method,status,x,y,z,scale,residual,true_x,true_y,true_z,error\n";
  for (std::size_t i = 0; i < count; ++i)
    for (std::size_t k = 0; k < 2; ++k) {
      const localizer::Estimate& e = r.estimates[i * 2 + k];
      expected += std::to_string(r.positions[i]) + "," + r.methods[k] + "," + localizer::statusName(e.status) + ",";
      if (e.status == localizer::Status::Ok)
        expected += studies::num(e.position.x()) + "," + studies::num(e.position.y()) + "," + studies::num(e.position.z()) + "," +
                    studies::num(e.scale) + "," + studies::num(e.residual);
      else
        expected += ",,,,";
      const Vec3& t = *r.truth[i];
      expected += "," + studies::num(t.x()) + "," + studies::num(t.y()) + "," + studies::num(t.z()) + ",";
      if (e.status == localizer::Status::Ok) expected += studies::num((e.position - t).norm());
      expected += "\n";
    }
  for (const int threads : {1, 2, 3, 0}) {
    std::string text;
    int pieces = 0;
    studies::writeEstimatesCsv(r, threads, [&](std::string_view part) { text += part, ++pieces; });
    EXPECT_EQ(pieces, 1 + 4) << threads;  // the header and four blocks
    EXPECT_TRUE(text == expected) << threads;
    EXPECT_TRUE(studies::estimatesCsv(r, threads) == expected) << threads;
  }
  int calls = 0;
  EXPECT_THROW(studies::writeEstimatesCsv(r, 2,
                                          [&](std::string_view) {
                                            if (++calls == 3) throw std::runtime_error("disk full");
                                          }),
               std::runtime_error);
  EXPECT_EQ(calls, 3);
}

TEST(Registry, TheClosedFormsSayWhatTheySupport) {
  const localizer::Method* ml = localizer::findMethod("ml");
  ASSERT_NE(ml, nullptr);
  EXPECT_TRUE(ml->supports(localizer::ForwardModel::Product));
  localizer::Options o;
  o.model = localizer::ForwardModel::Product;
  for (const auto& m : localizer::methods()) {
    if (m.name == "ml") continue;
    EXPECT_TRUE(m.closedForm) << m.name;
    const localizer::Estimate e = m.locate(localizer::Array{}, localizer::Measurements(0), o);
    EXPECT_EQ(e.status, localizer::Status::Unsupported) << m.name;
    EXPECT_EQ(std::string(localizer::statusName(e.status)), "unsupported");
    EXPECT_FALSE(e.note.empty());
  }
  EXPECT_EQ(localizer::findMethod("magic"), nullptr);
}

// readGapFiles gives back what runGap computed (the entries through summary.json, the rows
// through gap.csv's %.15g).
TEST(Gap, TheFilesReadBackAsTheResult) {
  const fs::path dir = scratch("gap");
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4.toml"), {"gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [2, 2, 2] }"});
  const studies::GapResult r = studies::runGap(d, {});
  ASSERT_TRUE(r.complete);
  studies::writeGapFiles(d, r, dir.string());
  const studies::GapResult back = studies::readGapFiles(dir.string());
  EXPECT_EQ(back.methods, r.methods);
  ASSERT_EQ(back.entries.size(), r.entries.size());
  for (std::size_t k = 0; k < r.entries.size(); ++k) {
    EXPECT_EQ(back.entries[k].method, r.entries[k].method);
    EXPECT_EQ(back.entries[k].ok, r.entries[k].ok);
    if (std::isnan(r.entries[k].err.rms)) EXPECT_TRUE(std::isnan(back.entries[k].err.rms));
    else EXPECT_DOUBLE_EQ(back.entries[k].err.rms, r.entries[k].err.rms);
  }
  ASSERT_EQ(back.rows.size(), r.rows.size());
  for (std::size_t k = 0; k < r.rows.size(); ++k) {
    EXPECT_EQ(back.rows[k].present, r.rows[k].present);
    EXPECT_EQ(back.rows[k].est.status, r.rows[k].est.status);
    if (r.rows[k].est.status == localizer::Status::Ok) {
      EXPECT_NEAR(back.rows[k].err.norm(), r.rows[k].err.norm(), 1e-15);
    }
  }
  EXPECT_EQ(studies::gapSummaryMarkdown(back), studies::gapSummaryMarkdown(r));
  // The scene's length unit travels with the study: its plots' axes default to it.
  EXPECT_EQ(back.lengthUnit, "cm");
  EXPECT_EQ(studies::gapLengthUnit(dir.string()), scenes::LengthUnit::Centimetre);
  spit(dir / "summary.json", R"({"length_unit": "mm"})");
  EXPECT_EQ(studies::gapLengthUnit(dir.string()), scenes::LengthUnit::Millimetre);
  spit(dir / "summary.json", R"({"length_unit": "furlong"})");
  EXPECT_THROW(studies::gapLengthUnit(dir.string()), InputError);
  EXPECT_EQ(studies::gapLengthUnit(scratch("gap-empty").string()), scenes::LengthUnit::Centimetre);  // no summary.json
}

// The glint points drawn on snapshots: on the mirror ball of mouse4 each measured pair's
// lies on the sphere where the reflection law holds (the normal bisects the directions to the
// emitter and the receiver), checked here from the geometry alone; one pair gives one point.
TEST(Pictures, GlintPointsObeyTheReflectionLaw) {
  const scenes::SceneDesc d = scenes::parseSceneFile(src("scenes/mouse4.toml"));
  const scenes::ObjectGeometry g = scenes::buildObject(d);
  const Vec3 c = d.positions.at(0);
  const auto pts = studies::glintPoints(d, g, c);
  ASSERT_EQ(pts.size(), 16u);
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const Vec3 x = pts[k].position, e = d.sensors[k / 4].emitterPosition(), r = d.sensors[k % 4].receiverPosition();
    EXPECT_EQ(pts[k].pair, d.sensors[k / 4].name + " -> " + d.sensors[k % 4].name);
    EXPECT_NEAR((x - c).norm(), g.radius_m(), 1e-12) << pts[k].pair;
    const Vec3 bisector = ((e - x).normalized() + (r - x).normalized()).normalized();
    EXPECT_GT(bisector.dot((x - c).normalized()), 1 - 1e-10) << pts[k].pair;
  }
  const auto one = studies::glintPoints(d, g, c, std::make_pair(std::size_t(0), std::size_t(1)));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].pair, "F1 -> F2");
  EXPECT_LT((one[0].position - pts[1].position).norm(), 1e-15);
}

// The cumulative-error figure draws every method under every assumed model: a method in its
// colour (render::methodStyle), the sum model solid and the product model dashed
// (render::modelStyle); with the sum model alone no line is dashed.
TEST(Pictures, TheCumulativeErrorShowsEachModelInItsLineStyle) {
  EXPECT_FALSE(render::modelStyle("sum").dashed);
  EXPECT_TRUE(render::modelStyle("product").dashed);
  EXPECT_FALSE(render::modelStyle("calibrated").dashed);
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4.toml"), {"gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [2, 2, 2] }"});
  auto cdfOf = [&](std::vector<optics::IdealModel> models) {
    studies::GapOptions o;
    o.models = std::move(models);
    const auto figs = studies::gapPlots(studies::runGap(d, o), "raytrace", "sum", 0.01, "cm");
    const auto it = std::find_if(figs.begin(), figs.end(), [](const auto& f) { return f.first == "gap-cdf"; });
    EXPECT_NE(it, figs.end());
    std::vector<std::string> texts;
    for (const auto& b : it->second.textBoxes()) texts.push_back(b.text);
    return std::make_pair(it->second.encode(render::PlotFormat::Svg), texts);
  };
  const auto [both, bothTexts] = cdfOf({optics::IdealModel::Sum, optics::IdealModel::Product});
  const auto [sum, sumTexts] = cdfOf({optics::IdealModel::Sum});
  EXPECT_NE(both.find("stroke-dasharray"), std::string::npos);
  EXPECT_EQ(sum.find("stroke-dasharray"), std::string::npos);
  auto has = [](const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); };
  EXPECT_TRUE(has(bothTexts, "sum model") && has(bothTexts, "product model") && has(bothTexts, "selig"));
  EXPECT_TRUE(has(sumTexts, "sum model") && !has(sumTexts, "product model"));
  // On a mirror ball hanebeck never gives an estimate (the readings are inadmissible for it):
  // the legend says so rather than naming a line that is not there.
  EXPECT_TRUE(has(bothTexts, "hanebeck (no estimate)") && !has(bothTexts, "hanebeck")) << ::testing::PrintToString(bothTexts);
}

// pairs.csv reads back (readGapPairs) as the study's powers, and its exponent is the least-
// squares slope of ln P on ln s over the sweep, refitted here.
TEST(Gap, PairsCsvReadsBackAndItsExponentIsTheLeastSquaresSlope) {
  const fs::path dir = scratch("gap-pairs");
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4.toml"), {"gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 5.0], steps = [3, 3, 3] }"});
  const studies::GapResult r = studies::runGap(d, {});
  studies::writeGapFiles(d, r, dir.string());
  const studies::GapPairs g = studies::readGapPairs(dir.string());
  EXPECT_EQ(g.models, (std::vector<std::string>{"sum", "product"}));
  const std::size_t n = d.sensors.size();
  ASSERT_EQ(g.rows.size(), r.positions.size() * n * n);
  std::map<std::string, std::vector<std::pair<double, double>>> lnsLnp;
  std::map<std::string, double> exponent;
  for (std::size_t j = 0; j < g.rows.size(); ++j) {
    const auto& row = g.rows[j];
    const std::size_t i = j / (n * n), k = j % (n * n);
    EXPECT_EQ(row.position, i);
    EXPECT_EQ(row.emitter + ">" + row.receiver, d.sensors[k / n].name + ">" + d.sensors[k % n].name);
    EXPECT_NEAR(row.power, r.power(Eigen::Index(i), Eigen::Index(k)), 1e-14 * row.power);
    const Vec3 e = d.sensors[k / n].emitterPosition(), rc = d.sensors[k % n].receiverPosition();
    EXPECT_NEAR(row.rangeSum, (r.positions[i] - e).norm() + (r.positions[i] - rc).norm(), 1e-15);
    EXPECT_NEAR(row.ratio[0], row.power / (row.gain[0] * row.ideal[0]), 1e-13 * row.ratio[0]);
    lnsLnp[row.emitter + ">" + row.receiver].push_back({std::log(row.rangeSum), std::log(row.power)});
    exponent[row.emitter + ">" + row.receiver] = row.exponent;
  }
  for (const auto& [pair, pts] : lnsLnp) {
    double mx = 0, my = 0, sxy = 0, sxx = 0;
    for (const auto& [x, y] : pts) mx += x / double(pts.size()), my += y / double(pts.size());
    for (const auto& [x, y] : pts) sxy += (x - mx) * (y - my), sxx += (x - mx) * (x - mx);
    EXPECT_NEAR(-sxy / sxx, exponent[pair], 1e-9 * std::abs(exponent[pair])) << pair;
  }
  // A malformed row is an input error naming the file and line.
  std::string text = slurp(dir / "pairs.csv");
  text.insert(text.find('\n', text.find('\n') + 1) + 1, "1,x,2,3,F1,F1,1,1,0,1,1,1,1,1,1,2\n");
  spit(dir / "pairs.csv", text);
  try {
    studies::readGapPairs(dir.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pairs.csv:3: x:"), std::string::npos) << e.what();
  }
}

// The maps of several pairs from one trace of the slice are each pair's own map, byte for
// byte (the traced powers are a pure function of seed, position, emitter and sample), for a
// ray-traced and an ideal scene.
TEST(Pictures, IntensityMapsOfSeveralPairsAreEachPairsOwnMap) {
  for (const char* model : {"raytrace", "ideal-product"}) {
    SCOPED_TRACE(model);
    const scenes::SceneDesc d = scenes::parseSceneFile(src("scenes/mouse4-lambert.toml"), {std::string("simulation.model=") + model,
                                                                                           "simulation.samples=300"});
    studies::Slice sl = studies::defaultSlice(d);
    sl.n = 6;
    const std::vector<std::pair<int, int>> pairs = {{0, 1}, {0, 0}, {2, 3}};
    const auto maps = studies::intensityMapPlots(d, pairs, sl, 2, 320, 240);
    ASSERT_EQ(maps.size(), pairs.size());
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const std::string one = studies::intensityMapPlot(d, pairs[i].first, pairs[i].second, sl, 1, 320, 240).encode(render::PlotFormat::Svg);
      EXPECT_EQ(maps[i].encode(render::PlotFormat::Svg), one) << pairs[i].first << " -> " << pairs[i].second;
      if (i > 0) {
        EXPECT_NE(maps[i].encode(render::PlotFormat::Svg), maps[0].encode(render::PlotFormat::Svg));
      }
    }
  }
}

// The CRLB map's GDOP panel at three cells against GDOP from finite differences of the range
// sums of every measured pair, written here; the map covers the intensity map's slice.
TEST(Pictures, CrlbMapsGdopIsTheRangeSumsDilution) {
  const scenes::SceneDesc d = scenes::parseSceneFile(src("scenes/mouse4.toml"));
  studies::Slice sl = studies::defaultSlice(d);
  sl.n = 9;
  studies::CrlbOptions o;
  o.noise.rel = 0.01;
  o.gain = d.simulation.gain;
  const studies::CrlbMaps m = studies::crlbMaps(d, sl, o);
  ASSERT_EQ(m.gdop.v.size(), 81u);
  ASSERT_EQ(m.sqrtTrace.v.size(), 81u);
  const std::size_t n = d.sensors.size();
  for (const int cell : {0, 40, 77}) {
    const int ix = cell % 9, iy = cell / 9;
    const double unit = scenes::toMetres(1.0, d.units);
    const Vec3 p(m.gdop.xc(ix) * unit, m.gdop.yc(iy) * unit, sl.level);
    Eigen::MatrixXd G(Eigen::Index(n * n), 3);
    for (std::size_t k = 0; k < n * n; ++k)
      for (int c = 0; c < 3; ++c) {
        Vec3 h = Vec3::Zero();
        h[c] = 1e-7;
        auto s = [&](const Vec3& q) {
          return (q - d.sensors[k / n].emitterPosition()).norm() + (q - d.sensors[k % n].receiverPosition()).norm();
        };
        G(Eigen::Index(k), c) = (s(p + h) - s(p - h)) / 2e-7;
      }
    const double gdop = std::sqrt((G.transpose() * G).inverse().trace());
    EXPECT_NEAR(m.gdop.v[std::size_t(cell)], gdop, 1e-6 * gdop) << cell;
    EXPECT_GT(m.sqrtTrace.v[std::size_t(cell)], 0) << cell;
  }
}

namespace {

// The fill colours of the plot markers in an SVG (a filled path with the markers' 0.8 px
// black outline), as fractions.
std::vector<render::Colour> markerFills(const std::string& svg) {
  std::vector<render::Colour> out;
  const std::string key = "fill-rule:nonzero;fill:rgb(";
  for (auto at = svg.find(key); at != std::string::npos; at = svg.find(key, at + 1)) {
    const auto end = svg.find('"', at);
    const std::string style = svg.substr(at, end - at);
    if (style.find("stroke-width:0.8;") == std::string::npos || style.find("stroke:rgb(0%,0%,0%)") == std::string::npos) continue;
    render::Colour c{};
    std::sscanf(style.c_str() + key.size(), "%lf%%,%lf%%,%lf%%", &c[0], &c[1], &c[2]);
    for (double& v : c) v /= 100;
    out.push_back(c);
  }
  return out;
}

bool near(const render::Colour& a, const render::Colour& b) {
  return std::abs(a[0] - b[0]) < 1e-4 && std::abs(a[1] - b[1]) < 1e-4 && std::abs(a[2] - b[2]) < 1e-4;
}

}  // namespace

// The ratio map's colours: 1 is the diverging map's neutral middle; the largest |log10 ratio|
// of the figure spans it, 10 at the red end and 0.1 at the blue end; no light is a cross.
TEST(Pictures, PairRatioColoursAreCentredOnOne) {
  studies::GapPairs g;
  g.models = {"sum"};
  const double ratios[2][4] = {{1, 1, 1, 1}, {10, 0.1, 1, 0}};
  for (int pair = 0; pair < 2; ++pair)
    for (int i = 0; i < 4; ++i) {
      studies::GapPairs::Row r;
      r.position = std::size_t(i);
      r.truth = Vec3(0.01 * (i % 2), 0.01 * (i / 2), 0.03);
      r.emitter = "A", r.receiver = pair ? "B" : "A";
      r.rangeSum = 0.06 + 0.01 * i, r.power = ratios[pair][i] > 0 ? 1e-6 / (i + 1) : 0, r.exponent = 2;
      r.ideal = {1}, r.gain = {r.power > 0 ? r.power / ratios[pair][i] : 1}, r.ratio = {ratios[pair][i]};
      g.rows.push_back(r);
    }
  const auto figs = studies::pairPlots(g, "sum", 0.01, "cm");
  ASSERT_EQ(figs.size(), 2u);
  EXPECT_EQ(figs[0].first, "pairs-ratio");
  const auto fills = markerFills(figs[0].second.encode(render::PlotFormat::Svg));
  ASSERT_EQ(fills.size(), 7u);  // 8 points, one without light (a cross, not filled)
  const render::Colour mid = render::colormap(render::Colormap::CoolWarm, 0.5);
  int neutral = 0;
  for (const auto& c : fills) neutral += near(c, mid);
  EXPECT_EQ(neutral, 5);
  EXPECT_TRUE(near(fills[4], render::colormap(render::Colormap::CoolWarm, 1.0)));  // ratio 10
  EXPECT_TRUE(near(fills[5], render::colormap(render::Colormap::CoolWarm, 0.0)));  // ratio 0.1
  EXPECT_THROW(studies::pairPlots(g, "product", 0.01, "cm"), InputError);
}

// A method's estimate with a non-finite gain (closed forms at the edge of the doubles) is not
// reported ok.
TEST(Registry, ANonFiniteGainIsNotAnEstimate) {
  localizer::Method m;
  m.name = "edge";
  m.run = [](const localizer::Array&, const localizer::Measurements&, const localizer::Options&) {
    localizer::Estimate e;
    e.status = localizer::Status::Ok;
    e.position = Vec3(0.01, 0.02, 0.03);
    e.scale = INFINITY;
    return e;
  };
  const localizer::Estimate e = m.locate(localizer::Array{}, localizer::Measurements(0), localizer::Options{});
  EXPECT_EQ(e.status, localizer::Status::Failed);
  EXPECT_NE(e.note.find("non-finite"), std::string::npos);
}

namespace {

// The control rows (the ideal input) of a gap study: every ok estimate is the truth to 1e-9 m,
// every other one says that the readings cannot give it (unidentifiable or insufficient).
void expectExactControlRows(const studies::GapResult& r, const std::string& label) {
  const std::size_t in = 0;  // GapInput::Ideal comes first
  ASSERT_EQ(r.inputs[in], studies::GapInput::Ideal);
  for (std::size_t i = 0; i < r.positions.size(); ++i)
    for (std::size_t mo = 0; mo < r.idealModels; ++mo)
      for (std::size_t me = 0; me < r.methods.size(); ++me) {
        const studies::GapRow& row = r.row(i, in, mo, me);
        if (!row.present || row.est.status == localizer::Status::Unsupported) continue;
        const auto st = row.est.status;
        if (st == localizer::Status::Ok) {
          EXPECT_LT(row.err.norm(), 1e-9) << label << " " << r.methods[me] << " " << r.models[mo].name() << " position " << i;
        } else {
          EXPECT_TRUE(st == localizer::Status::Unidentifiable || st == localizer::Status::Insufficient)
              << label << " " << r.methods[me] << " " << r.models[mo].name() << " position " << i << ": "
              << localizer::statusName(st) << " " << row.est.note;
        }
      }
}

}  // namespace

// Every shipped scene's gap study, on its own ideal readings, is exact or says why not.
TEST(Gap, ControlRowsOfEveryShippedSceneAreExact) {
  for (const auto& entry : fs::directory_iterator(src("scenes"))) {
    if (entry.path().extension() != ".toml") continue;
    const scenes::SceneDesc d = scenes::parseSceneFile(entry.path().string(), {"simulation.samples=200"});
    const studies::GapResult r = studies::runGap(d, {});
    ASSERT_TRUE(r.complete);
    expectExactControlRows(r, entry.path().filename().string());
  }
}

// Estimates in the array's plane are named: a Lambert ball under eq. 1 puts ml's best point
// on the sensors' plane (|z| ~ 1e-9 m), with status ok, at most positions.
TEST(Gap, EstimatesInTheArraysPlaneAreCounted) {
  // The plane test itself, on a tilted array: 1e-6 of the diameter from the plane.
  localizer::Array a;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Vec3(1, 2, 0).normalized()).toRotationMatrix();
  for (const Vec3& q : {Vec3(0.03, 0.02, 0), Vec3(0.09, 0.05, 0), Vec3(0.06, 0.10, 0), Vec3(0.02, 0.09, 0)}) {
    a.names.push_back("S"), a.emitters.push_back(turn * q), a.receivers.push_back(turn * q);
  }
  const studies::ArrayPlane plane(a);
  const double tol = 1e-6 * a.diameter();
  const Vec3 up = turn * Vec3::UnitZ(), inside = turn * Vec3(0.05, 0.04, 0);
  EXPECT_TRUE(plane.holds(inside + 0.9 * tol * up));
  EXPECT_TRUE(plane.holds(inside - 0.9 * tol * up));
  EXPECT_FALSE(plane.holds(inside + 1.1 * tol * up));
  // localize: one warning per method that has such estimates.
  studies::LocalizeResult r;
  r.methods = {"selig", "ml"};
  r.positions = {0, 1};
  auto est = [&](const Vec3& p) {
    localizer::Estimate e;
    e.status = localizer::Status::Ok, e.position = p;
    return e;
  };
  r.estimates = {est(inside + 0.03 * up), est(inside + 1e-9 * up), est(inside + 0.02 * up), est(inside + 0.04 * up)};
  const auto w = studies::inPlaneWarnings(a, r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].rfind("ml: 1 of its 2 estimates lie in the array's plane", 0), 0u) << w[0];
  // The gap study on mouse4-lambert's ray-traced readings.
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4-lambert.toml"), {"simulation.samples=2000", "gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [2, 2, 2] }"});
  studies::GapOptions o;
  o.methods = {localizer::findMethod("ml"), localizer::findMethod("selig")};
  const studies::GapResult g = studies::runGap(d, o);
  ASSERT_TRUE(g.complete);
  std::size_t mlIn = 0;
  for (const auto& e : g.entries) {
    if (e.input == "ideal" || e.method == "selig") {
      EXPECT_EQ(e.inPlane, 0u) << e.method << " " << e.input;
    }
    if (e.input == "raytrace" && e.method == "ml" && e.model == "sum") mlIn = e.inPlane;
  }
  EXPECT_GT(mlIn, 4u);
  EXPECT_NE(studies::inPlaneWarning(g).find("ml (raytrace, sum) " + std::to_string(mlIn) + " of 8"), std::string::npos) << studies::inPlaneWarning(g);
}

// The bound at a position on or below a planar array's plane, where no object can be, is
// refused with its reason (the ideal model reads a point and its mirror image alike, so
// cramerRao alone gives the mirror image's bound there); above the plane, and for an array
// with no plane, crlbOver is cramerRao.
TEST(Crlb, RefusesPositionsOnOrBelowTheSensorsPlane) {
  localizer::Array a;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Vec3(1, 2, 0).normalized()).toRotationMatrix();
  for (const Vec3& q : {Vec3(0.03, 0.02, 0), Vec3(0.09, 0.05, 0), Vec3(0.06, 0.10, 0), Vec3(0.02, 0.09, 0)})
    a.names.push_back("S"), a.emitters.push_back(turn * q), a.receivers.push_back(turn * q);
  const Vec3 up = turn * Vec3::UnitZ(), inside = turn * Vec3(0.05, 0.04, 0);
  a.facing = up;
  studies::CrlbOptions o;
  o.noise = studies::parseNoise("noise", "rel=0.01");
  const Vec3 above = inside + 0.03 * up, below = inside - 0.03 * up;
  const auto r = studies::crlbOver(a, {above, below, inside}, o);
  ASSERT_EQ(r.bounds.size(), 3u);
  const auto direct = localizer::cramerRao(a, above, o.model, o.gain, o.noise, o.gainUnknown);
  ASSERT_TRUE(direct.ok);
  EXPECT_TRUE(r.bounds[0].ok);
  EXPECT_EQ(r.bounds[0].sqrtTrace, direct.sqrtTrace);
  EXPECT_EQ(r.bounds[0].gdop, direct.gdop);
  EXPECT_TRUE(localizer::cramerRao(a, below, o.model, o.gain, o.noise, o.gainUnknown).ok);  // the mirror image's
  for (int i : {1, 2}) {
    EXPECT_FALSE(r.bounds[i].ok) << i;
    EXPECT_TRUE(std::isnan(r.bounds[i].gdop)) << i;
    EXPECT_EQ(r.bounds[i].note, "on or below the sensors' plane, where no object can be") << i;
  }
  const std::string csv = studies::crlbCsv(r);
  EXPECT_NE(csv.find(",,,,,,,,\"on or below the sensors' plane"), std::string::npos) << csv;
  // One element raised off the plane: no plane, no side, the bound everywhere.
  a.emitters[0] += 0.01 * up, a.receivers[0] += 0.01 * up;
  const auto off = studies::crlbOver(a, {below}, o);
  EXPECT_EQ(off.bounds[0].ok, localizer::cramerRao(a, below, o.model, o.gain, o.noise, o.gainUnknown).ok);
  EXPECT_EQ(off.bounds[0].note, localizer::cramerRao(a, below, o.model, o.gain, o.noise, o.gainUnknown).note);
}

// The gap study's noisy input carries the reading's noise as its standard error: ml on it is
// ml on the [noise] readings weighted by sqrt(stderr^2 + sigma^2), sigma the shot and read
// noise of the photodiode reading model (optics/noise.h; its formula written out here).
TEST(Gap, TheNoisyInputIsWeightedByTheReadingsNoise) {
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4-lambert.toml"), {"simulation.samples=2000", "gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [2, 1, 1] }"});
  ASSERT_TRUE(d.noise.has_value());
  studies::GapOptions o;
  o.methods = {localizer::findMethod("ml")};
  o.models = {optics::IdealModel::Sum};
  const studies::GapResult g = studies::runGap(d, o);
  ASSERT_TRUE(g.complete);
  const std::size_t in = std::size_t(std::find(g.inputs.begin(), g.inputs.end(), studies::GapInput::Noisy) - g.inputs.begin());
  ASSERT_LT(in, g.inputs.size());
  const localizer::Array a = studies::arrayOf(d);
  const std::size_t n = a.size();
  const optics::NoiseModel& nm = *d.noise;
  for (std::size_t i = 0; i < g.positions.size(); ++i) {
    localizer::Measurements m(n);
    double worstRatio = 0;
    for (std::size_t k = 0; k < n * n; ++k) {
      const double P = g.power(Eigen::Index(i), Eigen::Index(k)), se = g.stderr_(Eigen::Index(i), Eigen::Index(k));
      const auto& rec = d.sensors[k % n].receiver;
      const double q = optics::kElementaryCharge_C, t = nm.integrationTime_s, R = nm.photodiodeResponsivity_A_W;
      const double electrons = R * (P / rec.responsivity_A_W() + nm.ambientIrradiance_W_m2 * rec.area_m2()) * t / q + nm.darkCurrent_A * t / q;
      const double written = std::sqrt(electrons + nm.readNoise_e * nm.readNoise_e) * q / (R * t) * rec.responsivity_A_W();
      const double sigma = nm.sigma(P, rec.area_m2(), rec.responsivity_A_W());
      EXPECT_NEAR(sigma, written, 1e-12 * written);
      const double reading = raytrace::noisyReading(d, i, k / n, k % n, P);
      m.power(Eigen::Index(k / n), Eigen::Index(k % n)) = reading > 0 ? reading : std::nan("");
      m.stderr_(Eigen::Index(k / n), Eigen::Index(k % n)) = std::hypot(se, sigma);
      worstRatio = std::max(worstRatio, sigma / se);
    }
    EXPECT_GT(worstRatio, 10.0) << "the reading's noise dominates the Monte Carlo error";
    localizer::Options opt;
    opt.model = localizer::ForwardModel::Sum;
    const localizer::Estimate want = localizer::findMethod("ml")->locate(a, m, opt);
    const localizer::Estimate& got = g.row(i, in, 0, 0).est;
    ASSERT_EQ(got.status, want.status) << i;
    EXPECT_EQ(got.position, want.position) << i;
    EXPECT_EQ(got.fitP, want.fitP) << i;
  }
}

// Against a calibrated model, the ok estimates held on a face of its box are counted and
// named: by localize (one warning for the calibrated column) and by the gap study (per entry).
TEST(Gap, EstimatesOnTheCalibratedBoxsFacesAreCounted) {
  // The gap positions: a cell centre of the calibration grid, and 2.5 cm above its box.
  const scenes::SceneDesc d = scenes::parseSceneFile(
      src("scenes/mouse4.toml"), {"calibration.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [3, 3, 2] }",
                                  "gap.grid={ min = [4.5, 4.5, 3.5], max = [4.5, 4.5, 6.5], steps = [1, 1, 2] }"});
  studies::GapOptions o;
  o.methods = {localizer::findMethod("ml")};
  o.calibrated = studies::runCalibration(d, {}).model;
  const localizer::CalibratedModel& cal = *o.calibrated;
  const studies::GapResult g = studies::runGap(d, o);
  ASSERT_TRUE(g.complete);
  // The gap study: the calibrated entry counts the estimate above the box, the ideal laws none.
  std::size_t calibrated = 0;
  for (const auto& e : g.entries) {
    if (e.model != "calibrated") {
      EXPECT_EQ(e.onBoxFace, 0u) << e.method << " " << e.input << " " << e.model;
    } else {
      ++calibrated;
      EXPECT_EQ(e.ok, 2u) << e.input;
      EXPECT_EQ(e.onBoxFace, 1u) << e.input;
    }
  }
  EXPECT_EQ(calibrated, 1u);  // ml on the ray-traced input (mouse4 has no [noise] for a noisy one)
  const auto gw = studies::gapWarnings(g);
  EXPECT_TRUE(std::any_of(gw.begin(), gw.end(), [](const std::string& s) {
    return s.rfind("ml (raytrace, calibrated): 1 of its 2 estimates lie on a face of the calibrated box", 0) == 0;
  })) << (gw.empty() ? "no warnings" : gw.back());
  // localize on the same ray-traced readings: one warning for the calibrated column.
  const localizer::Array a = studies::arrayOf(d);
  studies::LocalizeOptions lo;
  lo.calibrated = &cal;
  const studies::LocalizeResult r = studies::localizeArrays(a, g.power, &g.stderr_, lo);
  ASSERT_EQ(r.ok, 2u);
  EXPECT_FALSE(cal.onFace(r.at(0, 0).position)) << r.at(0, 0).position.transpose();
  EXPECT_NEAR(r.at(1, 0).position.z(), 0.04, 1e-12);
  const auto w = studies::localizeWarnings(a, &cal, r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].rfind("calibrated: 1 of its 2 estimates lie on a face of the calibrated box (x 0.04 .. 0.06, y 0.04 .. 0.06, z 0.03 .. 0.04 m)", 0), 0u)
      << w[0];
  EXPECT_TRUE(studies::localizeWarnings(a, nullptr, r).empty());
}

// The estimates that are not ok, grouped by status and note, the most frequent first, named
// by their position indices; at most perMethod groups, a last line counting the rest.
TEST(Localize, StatusNotesGroupTheEstimatesThatAreNotOk) {
  studies::LocalizeResult r;
  r.methods = {"hanebeck", "ml"};
  auto est = [](localizer::Status s, const char* note) {
    localizer::Estimate e;
    e.status = s, e.note = note;
    return e;
  };
  const auto ok = est(localizer::Status::Ok, ""), zz = est(localizer::Status::Inadmissible, "z^2 < 0");
  const auto gain = est(localizer::Status::Inadmissible, "the gain is not positive");
  const auto few = est(localizer::Status::Insufficient, "too few"), failed = est(localizer::Status::Failed, "no convergence");
  r.positions = {3, 5, 8, 13, 21, 34};
  r.estimates = {zz, ok, gain, ok, zz, ok, zz, few, zz, failed, few, gain};  // [position][method]
  EXPECT_EQ(studies::statusNotes(r), (std::vector<std::string>{
                                         "hanebeck: 4 of 6 estimates inadmissible (positions 3, 8, 13, ...): z^2 < 0",
                                         "hanebeck: 1 of 6 estimates inadmissible (position 5): the gain is not positive",
                                         "hanebeck: 1 of 6 estimates insufficient (position 34): too few",
                                         "ml: 1 of 6 estimates insufficient (position 13): too few",
                                         "ml: 1 of 6 estimates failed (position 21): no convergence",
                                         "ml: 1 of 6 estimates inadmissible (position 34): the gain is not positive",
                                     }));
  const auto two = studies::statusNotes(r, 2);
  ASSERT_EQ(two.size(), 6u);
  EXPECT_EQ(two[2], "hanebeck: 1 more estimate not ok, for 1 other reason");
  EXPECT_EQ(studies::statusNotes(r, 1)[1], "hanebeck: 2 more estimates not ok, for 2 other reasons");
  r.estimates.assign(12, ok);
  EXPECT_TRUE(studies::statusNotes(r).empty());
}

// A method's fits below p = 0.001 are warned of when they are more than ten times what chance
// gives; estimates without a goodness of fit (NaN) are not counted.
TEST(Localize, FitWarningsCountTheMisfitsBeyondChance) {
  studies::LocalizeResult r;
  r.methods = {"ml", "selig"};
  auto est = [](double fitP) {
    localizer::Estimate e;
    e.status = localizer::Status::Ok, e.fitP = fitP;
    return e;
  };
  const double nan = std::nan("");
  for (std::size_t i = 0; i < 5000; ++i) {
    r.positions.push_back(i);
    r.estimates.push_back(est(i < 40 ? 1e-5 : 0.5));  // ml: 40 misfits of 5000, 8 times chance
    r.estimates.push_back(est(nan));
  }
  EXPECT_TRUE(studies::fitWarnings(r).empty());
  for (std::size_t i = 40; i < 60; ++i) r.estimates[2 * i] = est(1e-9);  // 60 of 5000: 12 times chance
  const auto w = studies::fitWarnings(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].rfind("ml: 60 of its 5000 estimates fit their readings worse than the standard errors allow", 0), 0u) << w[0];
  r.estimates[1] = est(1e-9);  // one selig estimate of 1 with a goodness of fit
  EXPECT_EQ(studies::fitWarnings(r).size(), 2u);
}

// Three co-located sensors: with the gain unknown no row is ok (the summary says
// unidentifiable); told the gain (--gain known), ml and the closed forms are exact.
TEST(Gap, ThreeColocatedSensorsAreUnidentifiableUntilTheGainIsKnown) {
  std::string toml = slurp(src("scenes/mouse4.toml"));
  const std::string f4 = "[[sensors]]\nname = \"F4\"\nposition = [2.0, 9.0, 0.0]\n\n";
  ASSERT_NE(toml.find(f4), std::string::npos);
  toml.erase(toml.find(f4), f4.size());
  const scenes::SceneDesc d = scenes::parseSceneString(toml, "tri.toml", {"simulation.samples=500"});
  EXPECT_FALSE(studies::identifiabilityOf(d).unknownGain.identifiable);
  EXPECT_TRUE(studies::identifiabilityOf(d).knownGain.identifiable);
  studies::GapOptions o;
  const studies::GapResult u = studies::runGap(d, o);
  expectExactControlRows(u, "tri, gain unknown");
  for (const auto& e : u.entries) EXPECT_EQ(e.ok, 0u) << e.input << " " << e.model << " " << e.method;
  const std::string md = studies::gapSummaryMarkdown(u);
  EXPECT_NE(md.find("| ideal | sum | ml | 0% | unidentifiable |"), std::string::npos) << md;
  EXPECT_EQ(md.find("| ideal | sum | ml | 100%"), std::string::npos);
  o.gain = studies::parseGain("--gain", "known");
  const studies::GapResult k = studies::runGap(d, o);
  expectExactControlRows(k, "tri, gain known");
  for (const auto& e : k.entries)
    if (e.input == "ideal") {
      EXPECT_EQ(e.ok, e.positions) << e.model << " " << e.method;
    }
  EXPECT_NE(studies::gapSummaryJson(k).find("\"gain\": \"known\""), std::string::npos);
}

TEST(Journal, TheSamplerIsPartOfTheRunsIdentity) {
  // A journal written with independent draws is not resumed by a Sobol' run (nor the reverse):
  // their blocks would mix two estimators' values.
  const std::string toml = "[[sensors]]\nname = \"A\"\nposition = [0.0, 0.0, 0.0]\n[[sensors]]\nname = \"B\"\nposition = [0.03, 0.0, 0.0]\n"
                           "[[sensors]]\nname = \"C\"\nposition = [0.0, 0.03, 0.0]\n[object]\nshape = \"sphere\"\nradius = 0.01\n"
                           "position = [0.0, 0.0, 0.05]\n[material]\nmodel = \"lambert\"\nreflectance = 0.5\n";
  const scenes::SceneDesc sobol = scenes::parseSceneString(toml, "s.toml");
  const scenes::SceneDesc independent = scenes::parseSceneString(toml, "s.toml", {"simulation.sampler=\"independent\""});
  EXPECT_EQ(studies::traceOptionsOf(independent, 10, 1).sampler, optics::SampleStream::Kind::Independent);
  EXPECT_EQ(studies::traceOptionsOf(sobol, 10, 1).sampler, optics::SampleStream::Kind::Sobol);
  EXPECT_NE(studies::runFingerprint("simulate", sobol, 10), studies::runFingerprint("simulate", independent, 10));
}

// A board outline is a simple polygon: inside and outside mean nothing for one that crosses
// itself. Each case is named by the vertex where it fails.
TEST(Layout, TheBoardOutlineIsASimplePolygon) {
  using studies::parsePolygon;
  auto errorOf = [](const std::string& text) {
    try {
      parsePolygon(text, 0.01, "--board");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(parsePolygon("0,0;10,0;10,10;0,10", 0.01, "--board").v.size(), 4u);
  EXPECT_EQ(parsePolygon("0,0;10,0;10,10;0,10;0,0", 0.01, "--board").v.size(), 4u);  // closed by repeating the first
  EXPECT_EQ(parsePolygon("0,0;10,0;10,10;5,3;0,10", 0.01, "--board").v.size(), 5u);  // non-convex is fine
  EXPECT_EQ(errorOf("0,0;10,10;10,0;0,5"), "--board 0,0;10,10;10,0;0,5: the outline crosses itself (the edge from vertex 1 meets "
                                           "the edge from vertex 3)");
  EXPECT_EQ(errorOf("0,0;10,0;5,0;0,10"), "--board 0,0;10,0;5,0;0,10: the outline folds back at vertex 2");
  EXPECT_EQ(errorOf("0,0;10,0;10,0;0,10"), "--board 0,0;10,0;10,0;0,10: vertex 3 repeats vertex 2");
  // Two squares touching at a corner (a figure eight through (10, 10)); the same with the
  // upper square's left side running down along the lower one's right side.
  EXPECT_NE(errorOf("0,0;10,0;10,10;20,10;20,20;10,20;10,10;0,10").find("crosses itself"), std::string::npos);
  EXPECT_NE(errorOf("0,0;10,0;10,10;20,10;20,20;10,20;10,5;0,10").find("crosses itself"), std::string::npos);
  // A narrow neck is not a crossing: (10, 11) passes 1 cm above the corner (10, 10).
  EXPECT_EQ(parsePolygon("0,0;10,0;10,10;20,10;20,20;10,20;10,11;0,10", 0.01, "--board").v.size(), 8u);
  // A bow tie crosses itself (its signed area cancels: it was called "no area").
  EXPECT_EQ(errorOf("0,0;10,10;10,0;0,10"), "--board 0,0;10,10;10,0;0,10: the outline crosses itself (the edge from vertex 1 meets "
                                            "the edge from vertex 3)");
  EXPECT_EQ(errorOf("0,0;10,0;20,0"), "--board 0,0;10,0;20,0: the outline folds back at vertex 3");  // along a line
  // Within the scenes' range of positions (1e6 m): a layout optimised on a larger board was
  // written with a sensor at 1000 km, a scene file glint then refused to read.
  EXPECT_EQ(errorOf("0,0;1e9,0;0,1e9"), "--board 0,0;1e9,0;0,1e9: vertex 2 (1e9,0) is out of range (components must be within 1e6 m, "
                                        "got 10000000 m)");
  EXPECT_EQ(parsePolygon("0,0;1e8,0;0,1e8", 0.01, "--board").v.size(), 3u);
}

// A board that cannot hold the sensors with their spacing is an input error, not an
// "optimised" scene with an infinite objective.
TEST(Layout, ABoardTooSmallForTheSensorsIsAnInputError) {
  using namespace studies;
  const scenes::SceneDesc d = scenes::parseSceneFile(GLINT_SOURCE_DIR "/scenes/mouse4.toml");
  LayoutOptimizeOptions o;
  o.board = parsePolygon("0,0;0.4,0;0,0.4", 0.01, "--board");  // holds two sensors 0.5 cm apart, not four
  o.minSpacing_m = 0.005;
  o.optimizer.restarts = 2;
  o.optimizer.maxEvaluations = 50;
  try {
    optimizeSensorLayout(d, o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--board: no layout of 4 sensors at least 0.5 cm apart was found inside the board", 0), 0u)
        << e.what();
  }
  o.board = parsePolygon("0,0;12,0;12,12;0,12", 0.01, "--board");
  const LayoutOptimizeResult r = optimizeSensorLayout(d, o);
  EXPECT_TRUE(std::isfinite(r.objective));
  EXPECT_LE(r.objective, r.initialObjective);
  // A 1 cm triangle holds them (two corners and two points inside), but the scene's layout,
  // clamped into its bounding box, puts all four on one point, where the CRLB is infinite:
  // the optimiser still returns, with a layout that keeps the board and the spacing.
  o.board = parsePolygon("0,0;1,0;0,1", 0.01, "--board");
  const LayoutOptimizeResult t = optimizeSensorLayout(d, o);
  ASSERT_TRUE(std::isfinite(t.objective));
  for (std::size_t i = 0; i < t.best.size(); ++i) {
    EXPECT_GE(o.board.signedDistance(t.best[i]), -1e-9);
    for (std::size_t j = 0; j < i; ++j) EXPECT_GE((t.best[i] - t.best[j]).norm(), 0.005 - 1e-9);
  }
}

// Every number flag reads its text the same way: strtod's syntax, the whole text, a finite
// value; an underflow is the number it rounds to (a subnormal), not an error.
TEST(Flags, NumbersAreReadWholeAndFiniteSubnormalsIncluded) {
  using studies::finiteNumber;
  EXPECT_EQ(finiteNumber("0.25"), 0.25);
  EXPECT_EQ(finiteNumber(" 3"), 3.0);
  EXPECT_EQ(finiteNumber("+2e-3"), 2e-3);
  EXPECT_EQ(finiteNumber("1e-320"), 1e-320);
  EXPECT_GT(*finiteNumber("1e-320"), 0.0);
  EXPECT_EQ(finiteNumber("4.9e-324"), std::numeric_limits<double>::denorm_min());
  EXPECT_EQ(finiteNumber("1e-400"), 0.0);  // rounds to zero: a number, refused by the bounds of each flag
  for (const char* bad : {"", " ", "1e999", "-1e999", "nan", "inf", "1,5", "1.5 ", "2x", "abs=1"})
    EXPECT_EQ(finiteNumber(bad), std::nullopt) << '"' << bad << '"';
  EXPECT_EQ(finiteNumber(std::string("1\0" "5", 3)), std::nullopt);  // no text hidden behind a NUL

  const studies::GainSetting g = studies::parseGain("--gain", "1e-320");
  EXPECT_EQ(g.kind, studies::GainSetting::Kind::Value);
  EXPECT_EQ(g.value, 1e-320);
  EXPECT_EQ(studies::parseNoise("--noise", "abs=1e-320").abs, 1e-320);
  for (const char* bad : {"0", "1e-400", "-1", "1e999", "nan"})
    EXPECT_THROW(studies::parseGain("--gain", bad), InputError) << bad;
  EXPECT_THROW(studies::parseNoise("--noise", "abs=1e-400"), InputError);
  EXPECT_EQ(studies::parsePolygon(" 0 , 0 ; 10,0;10,10 ", 0.01, "--board").v.size(), 3u);
}

// The [noise] ranges keep every electron count finite unless a receiver's responsivity far
// below 1 divides a huge power besides: that reading is bad input naming the pair and the
// position, never a NaN in measurements.csv.
TEST(Sweep, ANoisyReadingThatOverflowsIsAnInputError) {
  const std::string toml = "[receiver]\nresponsivity = 1e-30\n[[sensors]]\nname = \"A\"\nposition = [0.0, 0.0, 0.0]\n"
                           "[[sensors]]\nname = \"B\"\nposition = [0.03, 0.0, 0.0]\n[[sensors]]\nname = \"C\"\n"
                           "position = [0.0, 0.03, 0.0]\n[object]\nshape = \"sphere\"\nradius = 0.01\nposition = [0.0, 0.0, 0.05]\n"
                           "[noise]\nintegration_time_s = 1e9\nresponsivity = 1e30\n";
  const scenes::SceneDesc d = scenes::parseSceneString(toml, "n.toml");
  EXPECT_TRUE(std::isfinite(raytrace::noisyReading(d, 0, 0, 1, 1e-60)));
  try {
    raytrace::noisyReading(d, 3, 0, 1, 1e224);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("n.toml: [noise]: the reading of A -> B at position 3 is not a finite number"), std::string::npos)
        << e.what();
  }
}

TEST(CalibratedModel, RecordsTheSceneItsLightCameFromAndWarnsOfAnother) {
  // glint calibrate records each physics table of its scene; a scene whose object, material or
  // optics are written otherwise gets a warning naming those tables, and a change that does not
  // touch a pair's power (samples, sweeps, noise, seed) none.
  const std::string path = src("scenes/mouse4-lambert.toml");
  const scenes::SceneDesc d = scenes::parseSceneFile(path);
  localizer::CalibratedModel m;
  m.sceneTables = studies::physicsDigest(d);
  for (const char* t : {"object", "material", "emitter", "receiver", "sensors", "simulation", "units"}) EXPECT_TRUE(m.sceneTables.count(t)) << t;
  for (const char* t : {"positions", "gap", "calibration", "noise"}) EXPECT_FALSE(m.sceneTables.count(t)) << t;
  auto warning = [&](const std::vector<std::string>& sets) { return studies::modelSceneWarning(m, scenes::parseSceneFile(path, sets), "M"); };
  EXPECT_EQ(warning({}), "");
  EXPECT_EQ(warning({"simulation.samples=7", "simulation.seed=9", "calibration.samples=5", "noise.read_noise_e=1.0",
                     "positions.grid={ min = [5.0, 5.0, 4.0], max = [5.0, 5.0, 4.0], steps = [1, 1, 1] }"}),
            "");
  EXPECT_EQ(warning({"simulation.max_bounces=4"}), "") << "the default written out";
  const std::string w = warning({"object.radius=3.0", "material.reflectance=0.3"});
  EXPECT_NE(w.find("M was calibrated on a scene whose material, object differ from " + path + "'s"), std::string::npos) << w;
  EXPECT_NE(warning({"emitter.exponent=2.0"}).find("whose emitter differs from"), std::string::npos);
  EXPECT_NE(warning({"simulation.max_bounces=2"}).find("whose simulation differs from"), std::string::npos);
  EXPECT_NE(warning({"board.size=[10.0, 10.0]"}).find("whose board differs from"), std::string::npos) << "a table the calibration had not";
  // A model without the record (an older file, another tool): nothing to compare.
  EXPECT_EQ(studies::modelSceneWarning(localizer::CalibratedModel{}, scenes::parseSceneFile(path, {"object.radius=3.0"}), "M"), "");
  // The files a scene reads count by their bytes: a mesh edited under the same name.
  const fs::path dir = scratch("light_files");
  fs::create_directories(dir / "meshes");
  spit(dir / "scene.toml", slurp(src("scenes/ball-and-bezel.toml")));
  spit(dir / "meshes" / "bezel.obj", slurp(src("scenes/meshes/bezel.obj")));
  const std::string scene = (dir / "scene.toml").string();
  localizer::CalibratedModel b;
  b.sceneTables = studies::physicsDigest(scenes::parseSceneFile(scene));
  EXPECT_EQ(studies::modelSceneWarning(b, scenes::parseSceneFile(scene), "M"), "");
  spit(dir / "meshes" / "bezel.obj", slurp(src("scenes/meshes/bezel.obj")) + "# edited\n");
  const std::string edited = studies::modelSceneWarning(b, scenes::parseSceneFile(scene), "M");
  EXPECT_NE(edited.find("M was calibrated on a scene whose files (meshes, BRDF tables, patterns) differ from " + scene + "'s"), std::string::npos) << edited;
}

// Against a calibrated model the CRLB map spans the model's box and the sensors across, the
// box's heights up, a tenth wider each way (the bound is known in the box only); a slice's own
// extent wins. Its cells are cramerRaoCalibrated's bound at their centres.
TEST(Pictures, CrlbMapsAgainstACalibratedModelSpanItsBoxAndTheSensors) {
  const scenes::SceneDesc d = scenes::parseSceneFile(src("scenes/mouse4.toml"));
  const localizer::Array a = studies::arrayOf(d);
  const Vec3 lo(0.03, 0.03, 0.02), hi(0.08, 0.09, 0.06);
  const std::array<int, 3> steps{6, 7, 5};
  localizer::CalibrationData data;
  for (int k = 0; k < steps[2]; ++k)
    for (int j = 0; j < steps[1]; ++j)
      for (int i = 0; i < steps[0]; ++i)
        data.positions.push_back(lo + Vec3(i * (hi.x() - lo.x()) / (steps[0] - 1), j * (hi.y() - lo.y()) / (steps[1] - 1),
                                           k * (hi.z() - lo.z()) / (steps[2] - 1)));
  const std::size_t n = a.size();
  data.power.resize(Eigen::Index(data.positions.size()), Eigen::Index(n * n));
  for (std::size_t q = 0; q < data.positions.size(); ++q)
    for (std::size_t k = 0; k < n * n; ++k) {
      const Vec3& p = data.positions[q];
      const double s = (p - a.emitters[k / n]).norm() + (p - a.receivers[k % n]).norm();
      data.power(Eigen::Index(q), Eigen::Index(k)) = 1e-9 / (s * s);
    }
  data.stderr_ = 1e-3 * data.power;
  const localizer::CalibratedModel m = localizer::fitCalibratedTable(a, studies::sensorNormals(d), data, lo, hi, steps);
  studies::CrlbOptions o;
  o.noise.rel = 0.01;
  o.calibrated = &m;
  studies::Slice sl = studies::defaultSlice(d);
  sl.level = 0.04, sl.n = 20;
  const studies::CrlbMaps maps = studies::crlbMaps(d, sl, o);
  Vec3 xlo = lo, xhi = hi;
  for (const auto& s : d.sensors) xlo = xlo.cwiseMin(s.position_m), xhi = xhi.cwiseMax(s.position_m);
  const double unit = scenes::toMetres(1.0, d.units);
  EXPECT_NEAR(maps.sqrtTrace.x0 * unit, xlo.x() - 0.1 * (xhi.x() - xlo.x()), 1e-12);
  EXPECT_NEAR(maps.sqrtTrace.x1 * unit, xhi.x() + 0.1 * (xhi.x() - xlo.x()), 1e-12);
  EXPECT_NEAR(maps.sqrtTrace.y0 * unit, xlo.y() - 0.1 * (xhi.y() - xlo.y()), 1e-12);
  EXPECT_NEAR(maps.sqrtTrace.y1 * unit, xhi.y() + 0.1 * (xhi.y() - xlo.y()), 1e-12);
  EXPECT_EQ(maps.gdop.x0, maps.sqrtTrace.x0);
  std::size_t known = 0;
  for (int c = 0; c < 400; ++c) {
    const Vec3 p(maps.sqrtTrace.xc(c % 20) * unit, maps.sqrtTrace.yc(c / 20) * unit, 0.04);
    const double v = maps.sqrtTrace.v[std::size_t(c)];
    const bool inBox = (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
    EXPECT_EQ(std::isfinite(v), inBox) << c;
    if (!inBox) continue;
    ++known;
    const localizer::Crlb b = localizer::cramerRaoCalibrated(m, a, p, [](std::size_t, double P) { return 0.01 * P; }, true);
    EXPECT_NEAR(v, b.sqrtTrace, 1e-12 * b.sqrtTrace) << c;
  }
  EXPECT_GT(known, 100u) << "a quarter of the map or more is the box";
  sl.within = std::make_pair(Vec3(0.0, 0.0, 0.0), Vec3(0.2, 0.1, 0.0));
  const studies::CrlbMaps own = studies::crlbMaps(d, sl, o);
  EXPECT_NEAR(own.sqrtTrace.x1 * unit, 0.2, 1e-12);
  EXPECT_NEAR(own.sqrtTrace.y1 * unit, 0.1, 1e-12);
}
