// libFuzzer harness: every localiser fed arbitrary measurement vectors (any
// doubles: NaN, inf, negative, denormal, huge), arbitrary sensor layouts (3 to 8 sensors,
// possibly collinear or coincident) and options. No method may crash or throw; an `ok`
// estimate must be finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "glint/localizer/methods.h"
#include "glint/localizer/registry.h"
#include "glint/optics/ideal.h"

namespace {
struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  double real() {
    double v = 0;
    if (n >= sizeof v) {
      std::memcpy(&v, p, sizeof v);
      p += sizeof v, n -= sizeof v;
    }
    return v;
  }
  std::uint8_t byte() {
    if (!n) return 0;
    --n;
    return *p++;
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace glint::localizer;
  Reader in{data, size};
  const std::size_t ns = 3 + in.byte() % 6;
  const std::uint8_t flags = in.byte();
  Array a;
  for (std::size_t i = 0; i < ns; ++i) {
    a.names.push_back("S" + std::to_string(i));
    // Sensor coordinates: small integers (a planar grid, often degenerate) or raw doubles.
    auto coord = [&] { return flags & 1 ? in.real() : 0.01 * double(in.byte() % 16); };
    const double x = coord(), y = coord(), z = flags & 2 ? coord() : 0.0;
    a.emitters.emplace_back(x, y, z);
    a.receivers.emplace_back(x + (flags & 4 ? 0.002 : 0.0), y, z);
  }
  Measurements m(ns);
  for (std::size_t e = 0; e < ns; ++e)
    for (std::size_t r = 0; r < ns; ++r) {
      m.power(Eigen::Index(e), Eigen::Index(r)) = in.real();
      m.stderr_(Eigen::Index(e), Eigen::Index(r)) = flags & 8 ? in.real() : 0.0;
    }
  Options o;
  o.model = flags & 16 ? ForwardModel::Product : ForwardModel::Sum;
  // Options as the command line validates them: a known gain is positive and finite, noise
  // levels are non-negative and finite.
  if (flags & 32) {
    const double g = std::abs(in.real());
    if (g > 0 && std::isfinite(g)) o.gain = g;
  }
  if (flags & 64) {
    const double rel = std::abs(in.real()), abs = std::abs(in.real());
    if (std::isfinite(rel) && std::isfinite(abs)) o.noise = NoiseModel{rel, abs};
  }
  for (const auto& method : methods()) {
    const Estimate e = method.run(a, m, o);
    if (e.status == Status::Ok && !e.position.allFinite()) std::abort();
  }
  return 0;
}
