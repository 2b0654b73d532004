#include "glint/render/style.h"

#include <array>
#include <cstdint>
#include <utility>

namespace glint::render {

namespace {

struct Named {
  const char* name;
  MethodStyle style;
};

// The table. Changing a colour changes every picture (and the recorded snapshot bytes).
constexpr std::array<Named, 8> kStyles{{
    {"spheroid", {{0.00, 0.62, 0.45}, Marker::Circle}},       // bluish green
    {"sphere", {{0.80, 0.47, 0.65}, Marker::Square}},         // reddish purple
    {"hanebeck", {{0.90, 0.62, 0.00}, Marker::Triangle}},     // orange
    {"trilateration", {{0.34, 0.71, 0.91}, Marker::Circle}},  // sky blue
    {"selig", {{0.55, 0.25, 0.10}, Marker::Square}},          // brown
    {"ml", {{0.00, 0.45, 0.70}, Marker::Triangle}},           // blue
    {"calibrated", {{0.40, 0.40, 0.40}, Marker::Circle}},     // grey
    {"", {{0.60, 0.10, 0.60}, Marker::Square}},               // purple: the first of the fallbacks
}};

}  // namespace

MethodStyle methodStyle(const std::string& method) {
  for (const auto& n : kStyles)
    if (*n.name && method == n.name) return n.style;
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : method) h = (h ^ c) * 1099511628211ull;
  return kStyles[std::size_t(h % kStyles.size())].style;
}

ModelStyle modelStyle(const std::string& model) {
  if (model == "product") return {true, 2.0};
  return {false, 2.0};
}

}  // namespace glint::render
