// libFuzzer harness: the measurement-file reader on arbitrary text, for a fixed
// four-sensor array. Bad input must be an InputError naming the file and row.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "glint/localizer/measurement_file.h"
#include "glint/optics/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  glint::localizer::Array a;
  const char* names[] = {"F1", "F2", "F3", "F4"};
  const double xy[4][2] = {{0.03, 0.02}, {0.09, 0.05}, {0.06, 0.10}, {0.02, 0.09}};
  for (int i = 0; i < 4; ++i) {
    a.names.push_back(names[i]);
    a.emitters.emplace_back(xy[i][0], xy[i][1], 0.0);
    a.receivers.emplace_back(xy[i][0], xy[i][1], 0.0);
  }
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto set = glint::localizer::readMeasurementText(text, "fuzz.csv", a, size % 2 ? "measured" : "power");
    // Every kept reading is a positive finite number.
    for (const auto& m : set.data)
      for (Eigen::Index e = 0; e < 4; ++e)
        for (Eigen::Index r = 0; r < 4; ++r)
          if (m.usable(std::size_t(e), std::size_t(r)) && !(m.power(e, r) > 0 && std::isfinite(m.power(e, r)))) std::abort();
  } catch (const glint::InputError&) {
  }
  return 0;
}
