// Scene files written back: the scene's own text with the overrides applied and new sensors.
#include <cmath>
#include <sstream>

#include "glint/scenes/scene_parser.h"
#include "toml_reader.h"

namespace glint::scenes {

using detail::applyOverride;
using detail::whereOf;

std::string sceneWithSensors(const SceneDesc& d, const std::vector<std::string>& names, const std::vector<Vec3>& positions_m) {
  toml::table root;
  try {
    root = toml::parse(d.source, d.path);
  } catch (const toml::parse_error& e) {
    throw InputError(whereOf(e.source(), d.path) + "syntax error: " + std::string(e.description()));
  }
  for (const auto& o : d.overrides) applyOverride(root, o);
  toml::array* sensors = root["sensors"].as_array();
  GLINT_CHECK(sensors && !sensors->empty() && names.size() == positions_m.size(), "sensor count");
  while (sensors->size() > names.size()) sensors->erase(sensors->end() - 1);
  while (sensors->size() < names.size()) {
    toml::table copy = *sensors->back().as_table();
    sensors->push_back(std::move(copy));
  }
  const double unit = toMetres(1.0, d.units);
  for (std::size_t i = 0; i < positions_m.size(); ++i) {
    toml::table* t = sensors->get(i)->as_table();
    const Vec3 v = positions_m[i] / unit;
    // Rounded to 1e-9 of the unit: the file stays readable and the position exact to 1 nm.
    auto r = [](double x) { return std::round(x * 1e9) / 1e9; };
    t->insert_or_assign("position", toml::array{r(v.x()), r(v.y()), r(v.z())});
    t->insert_or_assign("name", names[i]);
  }
  std::ostringstream out;
  out << root << "\n";
  return out.str();
}

}  // namespace glint::scenes
