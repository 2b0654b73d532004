#pragma once
// Reader of the measurement file (docs/measurements.md). The header names the columns, in
// any order: position, emitter, receiver and the reading (power, or the column asked for, e.g.
// measured) are required; stderr and the truth x, y, z (all three or none) are optional;
// other columns are ignored. glint simulate writes position,x,y,z,emitter,receiver,power,stderr.
// Rows may come in any order, and pairs may be missing (a dead channel): the localisers use
// the pairs present. x, y, z may be empty (no truth). A reading that is NaN, infinite, zero
// or negative (after the readout) is reported (row number) and left out; with a readout, a
// reading at or above its saturation is left out and counted. Input errors — a missing
// required column, a column named twice, x without y and z, an unknown sensor name, a field
// that is not a number, a short row, a duplicate row, truth that differs within a position —
// throw InputError "FILE:ROW: ...", ROW the 1-based line number.
#include <istream>
#include <limits>
#include <string>
#include <vector>

#include "glint/localizer/types.h"

namespace glint::localizer {

struct MeasurementSet {
  std::vector<std::size_t> positions;  // position indices, ascending
  std::vector<Measurements> data;      // same order
  std::vector<std::string> notes;      // rows left out, each naming the file and row (the first kNamedNotes)
  std::size_t unnamed = 0;             // rows left out beyond those (a mostly dark sweep has thousands)
  std::size_t saturated = 0;           // readings left out at or above the readout's saturation
  static constexpr std::size_t kNamedNotes = 20;
  bool hasTruth = false;               // the file has x, y, z columns
};

// ADC counts to power: P = (counts - offset) * wattsPerCount, stderr * wattsPerCount; counts
// >= saturation are saturated.
struct Readout {
  double offset = 0, wattsPerCount = 1;
  double saturation = std::numeric_limits<double>::infinity();
};

// `column` is "power", "measured" (the noisy reading) or any column of the file. The file is
// memory-mapped and read by `threads` threads (0: all the machine's); the result, the notes
// and the first error do not depend on the count.
MeasurementSet readMeasurementFile(const std::string& path, const Array& array, const std::string& column = "power",
                                   const Readout* readout = nullptr, int threads = 0);
// The same from text or a stream (`path` names it in messages): for tests and the fuzzer.
MeasurementSet readMeasurementText(const std::string& text, const std::string& path, const Array& array,
                                   const std::string& column = "power", const Readout* readout = nullptr, int threads = 0);
MeasurementSet readMeasurementStream(std::istream& in, const std::string& path, const Array& array,
                                     const std::string& column = "power", const Readout* readout = nullptr, int threads = 0);

namespace detail {
// readMeasurementText with the parallel reader's window size (bytes; 4 MiB otherwise), so
// tests can put window boundaries anywhere in a small file. windowBytes = 0: one window and
// every row through the row-by-row reader (every check in the format's order), the
// reference the windowed reader must reproduce.
MeasurementSet readMeasurementWindows(const std::string& text, const std::string& path, const Array& array, const std::string& column,
                                      const Readout* readout, int threads, std::size_t windowBytes);
}  // namespace detail

}  // namespace glint::localizer
