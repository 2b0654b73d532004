// The measurement reader: good files and every input error, with file and row named.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "common.h"
#include "glint/localizer/measurement_file.h"
#include "glint/optics/error.h"

using namespace glint;
using namespace glint::localizer;
namespace fs = std::filesystem;

namespace {
const char* kHeader = "position,x,y,z,emitter,receiver,power,stderr\n";
std::string write(const std::string& name, const std::string& text) {
  const fs::path d = fs::temp_directory_path() / ("glint_test_meas_" + std::to_string(::getpid()));
  fs::create_directories(d);
  std::ofstream(d / name) << text;
  return (d / name).string();
}
Array abc() { return test::colocated({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}); }
std::string errorOf(const std::string& path) {
  try {
    readMeasurementFile(path, abc());
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}
#define EXPECT_CONTAINS(hay, needle) EXPECT_NE(std::string(hay).find(needle), std::string::npos) << (hay)
}  // namespace

TEST(MeasurementFile, ReadsAndLeavesOutBadPowers) {
  const std::string p = write("good.csv", std::string(kHeader) + "1,0.1,0.2,0.3,S0,S1,2.5e-3,1e-5\n" +
                                              "0,,,,S0,S0,1.0,0\n1,0.1,0.2,0.3,S1,S0,nan,0\n1,0.1,0.2,0.3,S2,S2,-1,0\n");
  const MeasurementSet s = readMeasurementFile(p, abc());
  ASSERT_EQ(s.positions, (std::vector<std::size_t>{0, 1}));
  EXPECT_FALSE(s.data[0].truth.has_value());
  ASSERT_TRUE(s.data[1].truth.has_value());
  EXPECT_EQ(*s.data[1].truth, Vec3(0.1, 0.2, 0.3));
  EXPECT_DOUBLE_EQ(s.data[1].power(0, 1), 2.5e-3);
  EXPECT_DOUBLE_EQ(s.data[1].stderr_(0, 1), 1e-5);
  EXPECT_FALSE(s.data[1].usable(1, 0));
  ASSERT_EQ(s.notes.size(), 2u);
  EXPECT_CONTAINS(s.notes[0], p + ":4: left out");
  EXPECT_CONTAINS(s.notes[1], p + ":5: left out");
}

TEST(MeasurementFile, InputErrorsNameFileAndRow) {
  EXPECT_CONTAINS(errorOf(write("h.csv", "position,x,y,z,emitter,power\n")), "h.csv:1: wrong header: no column \"receiver\"");
  EXPECT_CONTAINS(errorOf(write("hs.csv", "position, emitter, receiver, power\n")),
                  "hs.csv:1: wrong header: no column \"emitter\" (required: position, emitter, receiver, power; optional: x, y, z, "
                  "stderr); column 2 is \" emitter\": names are matched exactly, without trimming spaces");
  EXPECT_CONTAINS(errorOf(write("semi.csv", "position;emitter;receiver;power\n0;A;A;1,5\n")),
                  "semi.csv:1: wrong header: no column \"position\" (required: position, emitter, receiver, power; optional: x, y, z, "
                  "stderr); the header has no comma but semicolons: the file must be comma-separated, with '.' as the decimal point");
  EXPECT_CONTAINS(errorOf(write("tab.csv", "position\temitter\treceiver\tpower\n")), "the header has no comma but tabs");
  EXPECT_CONTAINS(errorOf(write("h2.csv", "position,emitter,receiver,power,power\n")), "h2.csv:1: the header names column \"power\" twice");
  EXPECT_CONTAINS(errorOf(write("h3.csv", "position,x,emitter,receiver,power\n")), "h3.csv:1: the truth needs all three columns x, y, z");
  EXPECT_CONTAINS(errorOf(write("e.csv", "")), "e.csv:1: empty file");
  EXPECT_CONTAINS(errorOf(write("n.csv", std::string(kHeader) + "0,0,0,1,S0,XX,1,0\n")),
                  "n.csv:2: receiver \"XX\" is not a sensor of the scene");
  EXPECT_CONTAINS(errorOf(write("f.csv", std::string(kHeader) + "0,0,0,1,S0,S1,abc,0\n")), "f.csv:2: power \"abc\" is not a number");
  EXPECT_CONTAINS(errorOf(write("s.csv", std::string(kHeader) + "0,0,0,1,S0,S1,1\n")), "s.csv:2: short row");
  EXPECT_CONTAINS(errorOf(write("d.csv", std::string(kHeader) + "0,0,0,1,S0,S1,1,0\n0,0,0,1,S0,S1,2,0\n")),
                  "d.csv:3: duplicate row for position 0, S0 -> S1");
  EXPECT_CONTAINS(errorOf(write("p.csv", std::string(kHeader) + "x,0,0,1,S0,S1,1,0\n")), "p.csv:2: position \"x\"");
  EXPECT_CONTAINS(errorOf(write("t.csv", std::string(kHeader) + "0,0,0,1,S0,S1,1,0\n0,0,0,2,S0,S0,1,0\n")),
                  "t.csv:3: x, y, z differ");
  EXPECT_CONTAINS(errorOf(write("missing.csv", "")).substr(0, 0) + errorOf("/no/such/file.csv"), "cannot open");
}

TEST(MeasurementFile, MeasuredColumn) {
  const std::string p =
      write("m.csv", "position,x,y,z,emitter,receiver,power,stderr,measured\n0,0,0,1,S0,S1,1.0,0,1.25\n");
  EXPECT_DOUBLE_EQ(readMeasurementFile(p, abc(), "measured").data[0].power(0, 1), 1.25);
  EXPECT_THROW(readMeasurementFile(write("m2.csv", std::string(kHeader) + "0,0,0,1,S0,S1,1,0\n"), abc(), "measured"),
               InputError);
}

// A spreadsheet's UTF-8 byte-order mark and CRLF line ends are not a wrong header.
TEST(MeasurementFile, ByteOrderMarkAndCrLf) {
  const std::string p = write("bom.csv", std::string("\xEF\xBB\xBF") + "position,x,y,z,emitter,receiver,power,stderr\r\n" +
                                             "0,0.1,0.2,0.3,S0,S1,2.5e-3,0\r\n");
  const MeasurementSet s = readMeasurementFile(p, abc());
  ASSERT_EQ(s.positions.size(), 1u);
  EXPECT_DOUBLE_EQ(s.data[0].power(0, 1), 2.5e-3);
}

// Numbers padded with blanks (spaces, tabs) on either side read as without them, as strtod
// reads the leading ones; names are matched exactly, and anything else after a number is an
// error.
TEST(MeasurementFile, NumbersPaddedWithBlanksReadAlike) {
  const std::string p = write("pad.csv", std::string(kHeader) + " 0 ,0.1 , 0.2,\t0.3\t,S0,S1,2.5e-3 ,\t1e-5 \n" +
                                             "0\t,0.1,0.2,0.3,S1,S0, 3.5e-3\t, \n");
  const MeasurementSet s = readMeasurementFile(p, abc());
  ASSERT_EQ(s.positions, (std::vector<std::size_t>{0}));
  ASSERT_TRUE(s.data[0].truth.has_value());
  EXPECT_EQ(*s.data[0].truth, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(s.data[0].power(0, 1), 2.5e-3);
  EXPECT_EQ(s.data[0].stderr_(0, 1), 1e-5);
  EXPECT_EQ(s.data[0].power(1, 0), 3.5e-3);
  EXPECT_CONTAINS(errorOf(write("padx.csv", std::string(kHeader) + "0,0.1,0.2,0.3,S0,S1,2.5e-3 x,0\n")), "padx.csv:2: power \"2.5e-3 x\" is not a number");
  EXPECT_CONTAINS(errorOf(write("padb.csv", std::string(kHeader) + "0,0.1,0.2,0.3,S0,S1, \t,0\n")), "padb.csv:2: power \" \t\" is not a number");
  EXPECT_CONTAINS(errorOf(write("padp.csv", std::string(kHeader) + " +0,0.1,0.2,0.3,S0,S1,1,0\n")), "padp.csv:2: position \" +0\" is not a non-negative integer");
  EXPECT_CONTAINS(errorOf(write("padn.csv", std::string(kHeader) + "0,0.1,0.2,0.3,S0 ,S1,1,0\n")), "padn.csv:2: emitter \"S0 \"");
}

// A real board's file: only the four required columns, rows in any order, pairs missing (a
// dead channel) and, with a readout, ADC counts with a saturated reading: the same estimate as
// the complete file without those pairs.
TEST(MeasurementFile, FourColumnsShuffledWithMissingAndSaturatedPairs) {
  const Array a = test::mouse4();  // cm, co-located
  const Vec3 p(5.2, 4.1, 3.3);
  const double g = 3.0;
  const Readout ro{100.0, 1e-4, 60000.0};  // P = (counts - 100) * 1e-4
  struct Row { std::size_t e, r; double P; };
  std::vector<Row> rows;
  for (std::size_t e = 0; e < 4; ++e)
    for (std::size_t r = 0; r < 4; ++r) rows.push_back({e, r, optics::idealSumPower(p, a.emitters[e], a.receivers[r], g)});
  // Counts: the largest reading saturates (it is set above 60000), two pairs are dropped.
  std::string counts = "receiver,power,emitter,position\n";
  std::vector<std::size_t> order = {5, 0, 13, 9, 2, 15, 7, 11, 1, 14, 3, 12, 8, 6, 10, 4};
  const std::set<std::size_t> dropped = {3, 9}, saturated = {0};
  char buf[160];
  for (std::size_t k : order) {
    if (dropped.count(k)) continue;
    const double c = saturated.count(k) ? 65535.0 : rows[k].P / ro.wattsPerCount + ro.offset;
    std::snprintf(buf, sizeof buf, "%s,%.17g,%s,7\n", a.names[rows[k].r].c_str(), c, a.names[rows[k].e].c_str());
    counts += buf;
  }
  const MeasurementSet s = readMeasurementText(counts, "counts.csv", a, "power", &ro);
  ASSERT_EQ(s.positions, std::vector<std::size_t>{7});
  EXPECT_EQ(s.saturated, 1u);
  EXPECT_FALSE(s.hasTruth);
  EXPECT_FALSE(s.data[0].truth.has_value());
  // The complete file (glint simulate's columns), without the three pairs, read as watts.
  Measurements ref(4);
  for (std::size_t k = 0; k < 16; ++k)
    if (!dropped.count(k) && !saturated.count(k)) ref.power(Eigen::Index(rows[k].e), Eigen::Index(rows[k].r)) = rows[k].P;
  for (std::size_t k = 0; k < 16; ++k) {
    const auto e = Eigen::Index(rows[k].e), r = Eigen::Index(rows[k].r);
    const bool gone = dropped.count(k) || saturated.count(k);
    EXPECT_EQ(std::isnan(s.data[0].power(e, r)), gone) << k;
    if (!gone) {
      EXPECT_NEAR(s.data[0].power(e, r), rows[k].P, 1e-12 * rows[k].P) << k;
    }
  }
  for (const char* name : {"ml", "hanebeck"}) {
    const Method* m = findMethod(name);
    const Estimate fromFile = m->locate(a, s.data[0], Options{}), fromRef = m->locate(a, ref, Options{});
    ASSERT_EQ(fromFile.status, Status::Ok) << name << " " << fromFile.note;
    EXPECT_LT((fromFile.position - fromRef.position).norm(), 1e-9) << name;
    EXPECT_LT((fromFile.position - p).norm(), 1e-6) << name;
  }
}

namespace {

// A file with everything the reader must get right: rows grouped and interleaved, truth
// present, absent and spelled differently, left-out powers, strtod-only syntax, CR LF and
// blank lines.
std::string messyFile(unsigned seed) {
  std::mt19937 rng(seed);
  const char* names[] = {"S0", "S1", "S2"};
  const char* powers[] = {"1e-3", "2.5e-3", "+4.5e-4", "0x1p-9", "0", "-1", "nan", "7.25E-05", "inf", "3"};
  std::string text = kHeader;
  std::vector<std::string> rows;
  for (int p = 0; p < 60; ++p) {
    const std::string truth = (p % 7 == 3) ? ",," : std::to_string(p % 11) + ".25," + std::to_string(p % 5) + ",0.5";
    for (int e = 0; e < 3; ++e)
      for (int r = 0; r < 3; ++r) {
        if ((p + e + r) % 9 == 4) continue;  // a missing pair
        std::string t = truth;
        if (p % 13 == 6 && e == 1) t = std::to_string(p % 11) + ".250," + std::to_string(p % 5) + ",0.50";  // same numbers, other text
        if (p % 13 == 8 && e == 2) t = std::to_string(p % 11) + ".250000000000001," + std::to_string(p % 5) + ",0.5";  // within 1e-12
        rows.push_back(std::to_string(p) + "," + t + "," + names[e] + "," + names[r] + "," + powers[rng() % 10] + "," +
                       (rng() % 3 ? "1e-6" : ""));
      }
  }
  // Interleave a few neighbouring rows (positions no longer contiguous).
  for (std::size_t i = 5; i + 3 < rows.size(); i += 17) std::swap(rows[i], rows[i + 3]);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    text += rows[i] + (i % 23 == 5 ? "\r\n" : "\n");
    if (i % 31 == 7) text += "\n";
    if (i % 37 == 9) text += "\r\n";
  }
  return text;
}

void expectSame(const MeasurementSet& a, const MeasurementSet& b, const std::string& what) {
  ASSERT_EQ(a.positions, b.positions) << what;
  EXPECT_EQ(a.notes, b.notes) << what;
  EXPECT_EQ(a.saturated, b.saturated) << what;
  EXPECT_EQ(a.hasTruth, b.hasTruth) << what;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    const auto &x = a.data[i], &y = b.data[i];
    EXPECT_EQ(x.truth.has_value(), y.truth.has_value()) << what << " position " << a.positions[i];
    if (x.truth && y.truth) {
      EXPECT_EQ(*x.truth, *y.truth) << what;
    }
    for (Eigen::Index e = 0; e < x.power.rows(); ++e)
      for (Eigen::Index r = 0; r < x.power.cols(); ++r) {
        const bool nx = std::isnan(x.power(e, r)), ny = std::isnan(y.power(e, r));
        EXPECT_EQ(nx, ny) << what;
        if (!nx && !ny) {
          EXPECT_EQ(x.power(e, r), y.power(e, r)) << what;
        }
        EXPECT_EQ(x.stderr_(e, r), y.stderr_(e, r)) << what;
      }
  }
}

std::string errorOfText(const std::string& text, int threads, std::size_t window, const Readout* ro = nullptr) {
  try {
    detail::readMeasurementWindows(text, "m.csv", abc(), "power", ro, threads, window);
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace

// The windowed, multi-threaded reader gives what reading row by row gives: the same data, the
// same notes in the same order, and the same first error, wherever the window boundaries fall.
TEST(MeasurementFile, ParallelWindowsReadLikeOneRowAtATime) {
  const Readout ro{0.0, 1.0, 2.0};  // counts >= 2 are saturated
  for (const unsigned seed : {1u, 2u, 3u}) {
    const std::string text = messyFile(seed);
    for (const Readout* readout : {static_cast<const Readout*>(nullptr), &ro}) {
      const MeasurementSet ref = detail::readMeasurementWindows(text, "m.csv", abc(), "power", readout, 1, 0);
      ASSERT_GT(ref.positions.size(), 50u);
      ASSERT_FALSE(ref.notes.empty());
      if (readout) {
        EXPECT_GT(ref.saturated, 0u);
      }
      for (const int threads : {1, 2, 3, 5})
        for (const std::size_t window : {std::size_t(1), std::size_t(17), std::size_t(64), std::size_t(300), std::size_t(4096)}) {
          const std::string what = "seed " + std::to_string(seed) + ", threads " + std::to_string(threads) + ", window " + std::to_string(window);
          expectSame(ref, detail::readMeasurementWindows(text, "m.csv", abc(), "power", readout, threads, window), what);
        }
      expectSame(ref, readMeasurementText(text, "m.csv", abc(), "power", readout), "the default reader");
    }
  }
}

TEST(MeasurementFile, ParallelWindowsReportTheFirstErrorOfTheFile) {
  const std::string good = messyFile(4);
  std::vector<std::string> lines;
  for (std::size_t at = 0; at < good.size();) {
    const std::size_t nl = good.find('\n', at);
    lines.push_back(good.substr(at, nl - at));
    at = nl + 1;
  }
  // Faults put at line k: a duplicate of an earlier row, truth that differs from the position's
  // earlier rows, a short row, a bad number, an unknown sensor, a bad position.
  auto withFault = [&](std::size_t k, int kind) {
    std::vector<std::string> l = lines;
    std::string row = l[2];  // a data row of position 0 (line 1 is the header)
    switch (kind) {
      case 0: l.insert(l.begin() + long(k), row); break;
      case 1: l.insert(l.begin() + long(k), "0,9,9,9,S2,S1,1e-3,"); break;
      case 2: l.insert(l.begin() + long(k), "3,1,2"); break;
      case 3: l.insert(l.begin() + long(k), "3,0.25,3,0.5,S0,S1,abc,1e-6"); break;
      case 4: l.insert(l.begin() + long(k), "3,0.25,3,0.5,S9,S1,1e-3,1e-6"); break;
      default: l.insert(l.begin() + long(k), "-3,0.25,3,0.5,S0,S1,1e-3,1e-6"); break;
    }
    std::string t;
    for (const auto& s : l) t += s + "\n";
    return t;
  };
  std::size_t checked = 0;
  for (const std::size_t k : {std::size_t(40), std::size_t(200), lines.size() - 1})
    for (int kind = 0; kind < 6; ++kind) {
      const std::string text = withFault(k, kind);
      const std::string ref = errorOfText(text, 1, 0);
      ASSERT_NE(ref, "<no error>") << "fault " << kind << " at line " << k;
      EXPECT_CONTAINS(ref, "m.csv:" + std::to_string(k + 1) + ": ");
      for (const int threads : {1, 2, 4})
        for (const std::size_t window : {std::size_t(1), std::size_t(50), std::size_t(333), std::size_t(1) << 20}) {
          EXPECT_EQ(errorOfText(text, threads, window), ref) << "fault " << kind << " at line " << k << ", threads " << threads
                                                             << ", window " << window;
          ++checked;
        }
    }
  // Two faults: the earlier one is reported, though a later window meets its own first.
  std::vector<std::string> l = lines;
  l.insert(l.begin() + 300, "3,0.25,3,0.5,S0,S1,abc,1e-6");
  l.insert(l.begin() + 100, "3,1,2");
  std::string t;
  for (const auto& s : l) t += s + "\n";
  const std::string ref = errorOfText(t, 1, 0);
  EXPECT_CONTAINS(ref, "m.csv:101: short row");
  for (const std::size_t window : {std::size_t(1), std::size_t(64), std::size_t(2000)}) EXPECT_EQ(errorOfText(t, 4, window), ref);
  EXPECT_GT(checked, 200u);
}
