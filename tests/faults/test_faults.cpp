// Fault injection: a full disk (every command that writes, at several points of its output),
// failing fsyncs, two runs into one folder, kill -9 twice with the journal cut between,
// corrupted journals and partial files, a mesh swapped between kill and resume, symbolic
// links where glint writes. Every case must end in the uninterrupted run's exact bytes or a
// nonzero exit with nothing under the final names (docs/robustness.md counts the cases).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <openssl/evp.h>

namespace fs = std::filesystem;

namespace {

struct Result {
  int code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }
// SHA-256 of bytes in lower-case hex (a journal record's digest).
std::string sha256Of(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr);
  std::string hex;
  for (unsigned int i = 0; i < n; ++i) {
    char h[3];
    std::snprintf(h, sizeof h, "%02x", md[i]);
    hex += h;
  }
  return hex;
}

// Rewrites every record of the journal at `path` (glint-journal 2: the magic and fingerprint
// lines, then "B INDEX LENGTH SHA256\n" PAYLOAD "\n") with the payload `rewrite` makes of it,
// its length and digest valid; returns how many records it rewrote.
int rewriteJournalRecords(const fs::path& path, const std::function<std::string(const std::string&)>& rewrite) {
  const std::string j = slurp(path);
  std::size_t at = j.find('\n', j.find('\n') + 1) + 1;  // after the magic and the fingerprint
  std::string out = j.substr(0, at);
  int records = 0;
  while (at < j.size()) {
    const std::size_t e = j.find('\n', at);
    std::istringstream head(j.substr(at, e - at));
    std::string b, sha;
    std::size_t index = 0, length = 0;
    head >> b >> index >> length >> sha;
    const std::string payload = rewrite(j.substr(e + 1, length));
    out += "B " + std::to_string(index) + " " + std::to_string(payload.size()) + " " + sha256Of(payload) + "\n" + payload + "\n";
    at = e + 1 + length + 1;
    ++records;
  }
  spit(path, out);
  return records;
}

fs::path scratch() {
  static const fs::path d = [] {
    const fs::path p = fs::temp_directory_path() / ("glint_test_faults_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string src(const std::string& rel) { return std::string(GLINT_SOURCE_DIR) + "/" + rel; }

// Runs glint with extra environment variables (NAME=VALUE).
Result glint(const std::vector<std::string>& args, const std::vector<std::string>& env = {}) {
  static int counter = 0;
  const fs::path o = scratch() / ("run" + std::to_string(counter) + ".out"), e = scratch() / ("run" + std::to_string(counter++) + ".err");
  std::string cmd = "env";
  for (const auto& v : env) cmd.append(" ").append(quote(v));
  cmd.append(" ").append(quote(GLINT_EXE));
  for (const auto& a : args) cmd.append(" ").append(quote(a));
  cmd.append(" >").append(quote(o.string())).append(" 2>").append(quote(e.string()));
  const int st = std::system(cmd.c_str());
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, slurp(o), slurp(e)};
}

// The environment of a full disk under `dir` after `bytes` bytes (or failing fsyncs).
std::vector<std::string> fullDisk(const fs::path& dir, long bytes, bool fsyncFails = false) {
  const char* asan = std::getenv("ASAN_OPTIONS");
  std::vector<std::string> env = {std::string("LD_PRELOAD=") + GLINT_FAULT_SHIM, "GLINT_FAULT_DIR=" + dir.string(),
                                  "GLINT_FAULT_BYTES=" + std::to_string(bytes),
                                  // the shim comes before the ASan runtime in a sanitized build
                                  std::string("ASAN_OPTIONS=") + (asan ? asan : "") + (asan ? ":" : "") + "verify_asan_link_order=0"};
  if (fsyncFails) env.push_back("GLINT_FAULT_FSYNC=1");
  return env;
}

// Every file below `dir` (relative names), the lock file left out and meta.json without its date.
std::map<std::string, std::string> filesBelow(const fs::path& dir) {
  std::map<std::string, std::string> m;
  if (!fs::exists(dir)) return m;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (!e.is_regular_file() || (name.size() >= 11 && name.compare(name.size() - 11, 11, ".glint.lock") == 0)) continue;
    std::string b = slurp(e.path());
    if (e.path().filename() == "meta.json") {
      const auto p = b.find("\"date\"");
      if (p != std::string::npos) b.erase(p, b.find('\n', p) - p);
    }
    m[fs::relative(e.path(), dir).string()] = b;
  }
  return m;
}

struct Case {
  std::string name;
  std::vector<std::string> args;  // {D} is the output folder under test
};

std::vector<std::string> withDir(const std::vector<std::string>& args, const fs::path& d) {
  std::vector<std::string> out;
  for (std::string a : args) {
    for (std::size_t p; (p = a.find("{D}")) != std::string::npos;) a.replace(p, 3, d.string());
    out.push_back(a);
  }
  return out;
}

// Inputs shared by the cases, made once outside the folders under test.
const fs::path& inputs() {
  static const fs::path in = [] {
    const fs::path p = scratch() / "inputs";
    fs::create_directories(p);
    const Result s = glint({"simulate", src("scenes/mouse4.toml"), "--out", (p / "sim").string(), "--quiet"});
    EXPECT_EQ(s.code, 0) << s.err;
    const Result g = glint({"gap", src("scenes/mouse4.toml"), "--set", "gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [2, 2, 2] }",
                            "--out", (p / "gap").string(), "--quiet"});
    EXPECT_EQ(g.code, 0) << g.err;
    return p;
  }();
  return in;
}

std::vector<Case> writingCommands() {
  const std::string m4 = src("scenes/mouse4.toml"), lam = src("scenes/mouse4-lambert.toml");
  const std::string smallGap = "gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 4.0], steps = [2, 2, 2] }";
  const std::string meas = (inputs() / "sim" / "measurements.csv").string(), gapDir = (inputs() / "gap").string();
  return {
      {"simulate", {"simulate", m4, "--out", "{D}/sim", "--quiet"}},
      {"simulate-raytrace", {"simulate", lam, "--model", "raytrace", "--set", "simulation.samples=1500", "--out", "{D}/sim", "--quiet"}},
      {"gap", {"gap", m4, "--set", smallGap, "--out", "{D}/gap", "--quiet"}},
      {"calibrate", {"calibrate", m4, "--set", "calibration.samples=2000", "--out", "{D}/cal/model.json", "--quiet"}},
      {"localize", {"localize", m4, "--measurements", meas, "--out", "{D}/est.csv", "--ellipsoids", "{D}/ell.csv"}},
      {"crlb", {"crlb", m4, "--out", "{D}/crlb.csv"}},
      {"layout-analyze", {"layout", "analyze", m4, "--out", "{D}/lay"}},
      {"layout-optimize", {"layout", "optimize", m4, "--board", "0,0;12,0;12,12;0,12", "--restarts", "0", "--max-evaluations", "20",
                           "--global-evaluations", "0", "--out", "{D}/opt.toml", "--quiet"}},
      {"mesh-obj", {"mesh", "sphere", "--level", "2", "--out", "{D}/s.obj"}},
      {"mesh-gltf", {"mesh", "sphere", "--level", "2", "--out", "{D}/s.gltf"}},
      {"render", {"render", m4, "--width", "160", "--height", "120", "--out", "{D}/r.png"}},
      {"plot-layout", {"plot", "layout", m4, "--size", "300x200", "--out", "{D}/p.png"}},
      {"plot-gap", {"plot", "gap", gapDir, "--out", "{D}/pg"}},
      {"paper-fig8", {"paper", "fig8", "--out", "{D}/f8", "--plot", "{D}/f8/f8.png"}},
      {"report", {"report", m4, "--set", smallGap, "--width", "200", "--out", "{D}/rep", "--quiet"}},
  };
}

}  // namespace

// A full disk at several points of each command's output, and failing fsyncs: the command
// either had the room (exit 0, the reference bytes) or exits 1 naming the OS error, with
// nothing under a final name and no temporary left behind.
TEST(Faults, FullDiskAndFailingFsyncForEveryCommandThatWrites) {
  int cases = 0, resumed = 0;
  for (const Case& c : writingCommands()) {
    const fs::path ref = scratch() / ("ref-" + c.name);
    const Result r = glint(withDir(c.args, ref));
    ASSERT_EQ(r.code, 0) << c.name << ": " << r.err;
    const auto expected = filesBelow(ref);
    ASSERT_FALSE(expected.empty()) << c.name;
    std::size_t total = 0;
    for (const auto& [n, b] : expected) total += b.size();
    // Nothing fits, a little, half the output, everything but the fsyncs fail (-1). The report
    // recomputes its whole study for each: two points suffice there.
    std::vector<long> points = {0L, 5000L, long(total / 2), -1L};
    if (c.name == "report") points = {long(total / 2), -1L};
    for (const long bytes : points) {
      const bool fsyncFails = bytes < 0;
      const fs::path d = scratch() / ("disk-" + c.name + "-" + std::to_string(bytes));
      fs::create_directories(d);
      const Result f = glint(withDir(c.args, d), fullDisk(d, fsyncFails ? 1L << 40 : bytes, fsyncFails));
      ++cases;
      const auto got = filesBelow(d);
      if (f.code == 0) {
        EXPECT_EQ(got, expected) << c.name << " " << bytes << ": exit 0 must mean the reference bytes";
        continue;
      }
      EXPECT_EQ(f.code, 1) << c.name << " " << bytes << ": " << f.err;
      EXPECT_NE(f.err.find(fsyncFails ? "Input/output error" : "No space left on device"), std::string::npos)
          << c.name << " " << bytes << ": " << f.err;
      for (const auto& [n, b] : expected) EXPECT_FALSE(got.count(n) && n.find(".journal") == std::string::npos) << c.name << " " << bytes << ": " << n << " exists";
      for (const auto& [n, b] : got) EXPECT_EQ(n.find(".tmp."), std::string::npos) << c.name << " " << bytes << ": temporary " << n << " left";
      // A journal left behind is for --resume: with the room back, the resumed run completes
      // with the reference bytes (an empty journal, left by a head that did not fit, was
      // "written by another run").
      bool journal = false;
      for (const auto& [n, b] : got) journal = journal || n.find(".journal") != std::string::npos;
      const bool resumable = c.name.rfind("simulate", 0) == 0 || c.name == "gap" || c.name == "calibrate";
      if (journal && resumable) {
        std::vector<std::string> again = withDir(c.args, d);
        again.push_back("--resume");
        const Result res = glint(again);
        EXPECT_EQ(res.code, 0) << c.name << " " << bytes << " resumed: " << res.err;
        EXPECT_NE(res.err.find("resume: "), std::string::npos) << c.name << " " << bytes << " resumed: says nothing of the journal: " << res.err;
        EXPECT_EQ(filesBelow(d), expected) << c.name << " " << bytes << " resumed";
        ++resumed;
      }
    }
  }
  std::cout << cases << " full-disk and fsync cases, " << resumed << " journals resumed\n";
}

namespace {

// Starts glint in the background; returns its pid.
pid_t start(const std::vector<std::string>& args) {
  std::vector<std::string> store(args.begin(), args.end());
  std::string exe = GLINT_EXE;
  std::vector<char*> argv{exe.data()};
  for (auto& s : store) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!::freopen("/dev/null", "w", stdout) || !::freopen("/dev/null", "w", stderr)) ::_exit(126);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

int records(const fs::path& journal) {
  const std::string j = slurp(journal);
  int n = 0;
  for (std::size_t p = 0; (p = j.find("\nB ", p)) != std::string::npos; ++p) ++n;
  return n;
}

// Runs glint and SIGKILLs it once its journal holds `k` records; true when it was killed.
bool killAfter(const std::vector<std::string>& args, const fs::path& journal, int k) {
  const pid_t pid = start(args);
  for (int t = 0; t < 6000 && records(journal) < k; ++t) ::usleep(5000);
  ::kill(pid, SIGKILL);
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFSIGNALED(st);
}

// 48 positions in 12 blocks of 4 (about 1 s on one thread: long enough to be killed at a
// chosen block, short enough under the sanitizers).
std::vector<std::string> sweepArgs(const fs::path& out) {
  return {"simulate", src("scenes/mouse4-lambert.toml"), "--model", "raytrace", "--set",
          "positions.grid={ min = [3.0, 3.0, 2.0], max = [8.0, 9.0, 6.0], steps = [4, 4, 3] }", "--set", "simulation.samples=4000",
          "--threads", "1", "--quiet", "--out", out.string()};
}

}  // namespace

TEST(Faults, TwoRunsIntoOneFolder) {
  const fs::path ref = scratch() / "two-ref", d = scratch() / "two";
  ASSERT_EQ(glint(sweepArgs(ref)).code, 0);
  const pid_t first = start(sweepArgs(d));
  for (int t = 0; t < 2000 && records(d / "measurements.csv.journal") < 1; ++t) ::usleep(5000);
  std::vector<std::string> second = sweepArgs(d);
  second.push_back("--set");
  second.push_back("simulation.seed=2");
  const Result r = glint(second);
  int st = 0;
  ::waitpid(first, &st, 0);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("another glint run (pid " + std::to_string(first) + ")"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(d.string()), std::string::npos) << r.err;
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  EXPECT_EQ(slurp(d / "measurements.csv"), slurp(ref / "measurements.csv")) << "the first run's bytes";
  EXPECT_NE(slurp(d / "meta.json").find("\"seed\": 1"), std::string::npos);
  EXPECT_FALSE(fs::exists(d / ".glint.lock")) << "the lock file ends with the run that held it";
  EXPECT_FALSE(fs::exists(ref / ".glint.lock"));
}

// Killed, the journal's last record cut, resumed and killed again, cut again, resumed to
// the end: the uninterrupted run's bytes.
TEST(Faults, KilledTwiceWithTheJournalCutBetween) {
  const fs::path ref = scratch() / "kill-ref", d = scratch() / "kill";
  ASSERT_EQ(glint(sweepArgs(ref)).code, 0);
  const fs::path journal = d / "measurements.csv.journal";
  std::vector<std::string> resume = sweepArgs(d);
  resume.push_back("--resume");
  ASSERT_TRUE(killAfter(sweepArgs(d), journal, 2));
  EXPECT_TRUE(fs::exists(d / ".glint.lock")) << "a killed run cannot remove its lock file";
  std::string j = slurp(journal);
  fs::resize_file(journal, j.size() - 7);  // cut inside the last record
  ASSERT_TRUE(killAfter(resume, journal, 5));
  j = slurp(journal);
  fs::resize_file(journal, j.size() - 40);
  const Result r = glint(resume);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(d / "measurements.csv"), slurp(ref / "measurements.csv"));
  EXPECT_EQ(slurp(d / "meta.json").substr(0, 200), slurp(ref / "meta.json").substr(0, 200));
  EXPECT_FALSE(fs::exists(journal));
  EXPECT_FALSE(fs::exists(d / ".glint.lock")) << "the run that completes removes the killed runs' lock file";
}

// Each corruption of a killed run's journal or partial file: the resumed run restarts from
// the last good block (saying so) and writes the uninterrupted run's bytes.
TEST(Faults, CorruptedJournalsAndPartialFilesAreNotTrusted) {
  const fs::path ref = scratch() / "corrupt-ref";
  ASSERT_EQ(glint(sweepArgs(ref)).code, 0);
  const std::string want = slurp(ref / "measurements.csv");
  struct Corruption {
    std::string name;
    std::function<void(const fs::path& dir)> apply;
  };
  auto flipIn = [](const fs::path& file, std::size_t fromEnd) {
    std::string b = slurp(file);
    char& c = b[b.size() - fromEnd];
    c = c == '1' ? '2' : '1';
    spit(file, b);
  };
  const std::vector<Corruption> corruptions = {
      {"journal-offset-digit", [&](const fs::path& d) {  // the partial file's length in the last record
         std::string j = slurp(d / "measurements.csv.journal");
         const std::size_t p = j.rfind("\nB ");
         const std::size_t q = j.find('\n', p + 1) + 1;  // the payload: "END SHA ..."
         j[q] = j[q] == '9' ? '8' : char(j[q] + 1);
         spit(d / "measurements.csv.journal", j);
       }},
      {"journal-budget-digit", [&](const fs::path& d) { flipIn(d / "measurements.csv.journal", 12); }},
      {"journal-block-count", [&](const fs::path& d) {
         std::string j = slurp(d / "measurements.csv.journal");
         const std::size_t p = j.rfind("\nB ");
         j[p + 3] = j[p + 3] == '9' ? '8' : char(j[p + 3] + 1);
         spit(d / "measurements.csv.journal", j);
       }},
      {"journal-older-layout", [&](const fs::path& d) {
         // Every record rewritten, with a valid length and digest, as the layout before the
         // samples drawn (no "s2", no RUNS SAMPLES SMIN SMAX): none is trusted, each block is
         // traced again, and meta.json's counts are the reference's.
         const int records = rewriteJournalRecords(d / "measurements.csv.journal", [](const std::string& payload) {
           std::istringstream fields(payload);
           std::vector<std::string> tok;
           for (std::string w; fields >> w;) tok.push_back(w);
           EXPECT_GE(tok.size(), 19u);
           EXPECT_EQ(tok[0], "s2");
           if (tok.size() < 19) return payload;
           tok.erase(tok.begin() + 14, tok.begin() + 18);
           tok.erase(tok.begin());
           std::string old;
           for (const auto& w : tok) old += (old.empty() ? "" : " ") + w;
           return old;
         });
         EXPECT_GE(records, 1);
       }},
      {"partial-byte", [&](const fs::path& d) { flipIn(d / "measurements.csv.partial", 30); }},
      {"partial-truncated", [&](const fs::path& d) {
         const auto size = fs::file_size(d / "measurements.csv.partial");
         fs::resize_file(d / "measurements.csv.partial", size - 100);
       }},
  };
  for (const auto& c : corruptions) {
    const fs::path d = scratch() / ("corrupt-" + c.name);
    ASSERT_TRUE(killAfter(sweepArgs(d), d / "measurements.csv.journal", 3)) << c.name;
    c.apply(d);
    std::vector<std::string> resume = sweepArgs(d);
    resume.push_back("--resume");
    const Result r = glint(resume);
    ASSERT_EQ(r.code, 0) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find("resume: "), std::string::npos) << c.name;
    EXPECT_EQ(slurp(d / "measurements.csv"), want) << c.name;
    const auto meta = [](const fs::path& dir) {
      std::string m = slurp(dir / "meta.json");
      return m.substr(0, m.find("\"date\""));  // the date is the run's own
    };
    EXPECT_EQ(meta(d), meta(ref)) << c.name;
    if (c.name == "journal-older-layout") {
      EXPECT_NE(r.err.find("resume: 0 of"), std::string::npos) << r.err;
    }
  }
  // The gap study's journal: a flipped byte in a record.
  const std::string grid = "gap.grid={ min = [4.0, 4.0, 3.0], max = [6.0, 6.0, 5.0], steps = [3, 3, 2] }";
  auto gapArgs = [&](const fs::path& out) {
    return std::vector<std::string>{"gap", src("scenes/mouse4-lambert.toml"), "--set", grid, "--set", "simulation.samples=6000",
                                    "--threads", "1", "--quiet", "--out", out.string()};
  };
  const fs::path gref = scratch() / "gap-ref", gd = scratch() / "gap-corrupt";
  ASSERT_EQ(glint(gapArgs(gref)).code, 0);
  ASSERT_TRUE(killAfter(gapArgs(gd), gd / "gap.journal", 2));
  flipIn(gd / "gap.journal", 20);
  std::vector<std::string> resume = gapArgs(gd);
  resume.push_back("--resume");
  const Result r = glint(resume);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"gap.csv", "gap.npy", "pairs.csv"}) EXPECT_EQ(slurp(gd / f), slurp(gref / f)) << f;
  // Its records rewritten, with valid lengths and digests, in the block layout before the
  // layout tag and the samples drawn: none is trusted, every block is traced again.
  const fs::path go = scratch() / "gap-older-layout";
  ASSERT_TRUE(killAfter(gapArgs(go), go / "gap.journal", 2));
  const int records = rewriteJournalRecords(go / "gap.journal", [](const std::string& payload) {
    EXPECT_EQ(payload.substr(0, 4), "GBP2");
    std::uint64_t n = 0;
    std::memcpy(&n, payload.data() + 8, sizeof n);
    const std::size_t valid = 8 + 8 + 2 * n * 8 + 4 * 8;  // the budget's valid byte
    return payload.substr(8, valid + 1 - 8) + payload.substr(valid + 1 + 32);
  });
  ASSERT_GE(records, 2);
  std::vector<std::string> resumeOld = gapArgs(go);
  resumeOld.push_back("--resume");
  const Result ro = glint(resumeOld);
  ASSERT_EQ(ro.code, 0) << ro.err;
  EXPECT_NE(ro.err.find("resume: 0 of"), std::string::npos) << ro.err;
  for (const char* f : {"gap.csv", "gap.npy", "pairs.csv"}) EXPECT_EQ(slurp(go / f), slurp(gref / f)) << f;
}

// A mesh replaced between kill and resume: the journal belongs to another run (exit 2), and
// nothing is published.
TEST(Faults, AMeshSwappedBetweenKillAndResumeIsRefused) {
  const fs::path d = scratch() / "swap", in = scratch() / "swap-in";
  fs::create_directories(in);
  fs::copy_file(src("scenes/hand-left.toml"), in / "scene.toml");
  fs::copy_file(fs::path(GLINT_ASSET_DIR) / "hands" / "left.glb", in / "hand.glb");
  std::vector<std::string> args = {"simulate", (in / "scene.toml").string(), "--model", "raytrace", "--set", "object.mesh=\"hand.glb\"",
                                   "--set", "positions.grid={ min = [5.5, 6.0, 7.0], max = [5.5, 6.0, 15.0], steps = [1, 1, 16] }",
                                   "--set", "simulation.samples=20000", "--threads", "1", "--quiet", "--out", d.string()};
  ASSERT_TRUE(killAfter(args, d / "measurements.csv.journal", 1));
  fs::copy_file(fs::path(GLINT_ASSET_DIR) / "hands" / "right.glb", in / "hand.glb", fs::copy_options::overwrite_existing);
  args.push_back("--resume");
  const Result r = glint(args);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("written by another run"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "measurements.csv"));
}

// Symbolic links where glint writes its partial file or journal: refused (exit 1), the
// target untouched; a killed run's temporaries are removed by the next run.
TEST(Faults, SymbolicLinksAndStaleTemporaries) {
  const fs::path victim = scratch() / "victim.txt";
  spit(victim, "precious\n");
  for (const char* link : {"measurements.csv.partial", "measurements.csv.journal"}) {
    const fs::path d = scratch() / (std::string("link-") + link);
    fs::create_directories(d);
    fs::create_symlink(victim, d / link);
    const Result r = glint({"simulate", src("scenes/mouse4.toml"), "--out", d.string(), "--quiet"});
    EXPECT_EQ(r.code, 1) << link << ": " << r.err;
    EXPECT_NE(r.err.find("symbolic link"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(victim), "precious\n") << link;
    EXPECT_FALSE(fs::exists(d / "measurements.csv"));
  }
  const fs::path d = scratch() / "stale";
  fs::create_directories(d);
  spit(d / ".meta.json.tmp.999999999.0123456789abcdef", "left by a killed run");
  ASSERT_EQ(glint({"simulate", src("scenes/mouse4.toml"), "--out", d.string(), "--quiet"}).code, 0);
  EXPECT_FALSE(fs::exists(d / ".meta.json.tmp.999999999.0123456789abcdef"));
}

// A scene read from a pipe (`glint simulate <(cat scene.toml)`) is read once: its bytes, not
// an empty second read, are what meta.json and the journal's fingerprint hash.
TEST(Faults, AScenePipeIsReadOnceAndHashedByItsBytes) {
  const fs::path d = scratch() / "pipe", ref = scratch() / "pipe-ref", fifo = scratch() / "scene.fifo";
  ASSERT_EQ(glint({"simulate", src("scenes/mouse4.toml"), "--out", ref.string(), "--quiet"}).code, 0);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const std::string text = slurp(src("scenes/mouse4.toml"));
  const pid_t writer = ::fork();
  if (writer == 0) {
    std::ofstream(fifo, std::ios::binary) << text;
    ::_exit(0);
  }
  const Result r = glint({"simulate", fifo.string(), "--out", d.string(), "--quiet"});
  ::waitpid(writer, nullptr, 0);
  ASSERT_EQ(r.code, 0) << r.err;
  auto sha = [](const std::string& meta) {
    const auto p = meta.find("\"scene_sha256\": \"");
    return p == std::string::npos ? std::string() : meta.substr(p + 17, 64);
  };
  EXPECT_EQ(sha(slurp(d / "meta.json")), sha(slurp(ref / "meta.json")));
  EXPECT_NE(sha(slurp(d / "meta.json")), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(slurp(d / "measurements.csv"), slurp(ref / "measurements.csv"));
}
