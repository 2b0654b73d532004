// The measurement reader: good files and every input error, with file and row named.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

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
  EXPECT_CONTAINS(errorOf(write("h.csv", "position,x,y,z,emitter,receiver,power\n")), "h.csv:1: wrong header");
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
