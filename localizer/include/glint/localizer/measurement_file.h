#pragma once
// Reader of the measurement file (docs/measurements.md): the header must begin with
//     position,x,y,z,emitter,receiver,power,stderr
// (more columns may follow, e.g. measured). Rows may come in any order; x, y, z may be
// empty (no truth). A reading that is NaN, infinite, zero or negative is reported (row
// number) and left out. Input errors — a missing or wrong header, an unknown sensor name,
// a field that is not a number, a short row, a duplicate row, truth that differs within a
// position — throw InputError "FILE:ROW: ...", ROW the 1-based line number.
#include <istream>
#include <string>
#include <vector>

#include "glint/localizer/types.h"

namespace glint::localizer {

struct MeasurementSet {
  std::vector<std::size_t> positions;  // position indices, ascending
  std::vector<Measurements> data;      // same order
  std::vector<std::string> notes;      // rows left out, each naming the file and row
};

// `column` is "power" or "measured" (the noisy reading).
MeasurementSet readMeasurementFile(const std::string& path, const Array& array, const std::string& column = "power");
// The same from text or a stream (`path` names it in messages): for tests and the fuzzer.
MeasurementSet readMeasurementText(const std::string& text, const std::string& path, const Array& array,
                                   const std::string& column = "power");
MeasurementSet readMeasurementStream(std::istream& in, const std::string& path, const Array& array,
                                     const std::string& column = "power");

}  // namespace glint::localizer
