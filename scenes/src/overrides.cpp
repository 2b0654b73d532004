// --set KEY=VALUE overrides of a scene file's TOML tree (docs/scene-format.md, "Errors").
#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>

#include "toml_reader.h"

namespace glint::scenes::detail {

// --set KEY=VALUE: VALUE is a TOML value; a bare word that is not valid TOML is taken as a
// string (so --set simulation.model=raytrace works without quotes).
void applyOverride(toml::table& root, const std::string& arg) {
  const std::string where = "--set " + arg;
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError(where + ": expected KEY=VALUE");
  const std::string key = arg.substr(0, eq);
  const std::string value = arg.substr(eq + 1);
  toml::table snippet;
  try {
    snippet = toml::parse("v = " + value, where);
  } catch (const toml::parse_error& e) {
    const bool bare = !value.empty() && value.find_first_of("[]{}\"'=#\n") == std::string::npos;
    if (!bare) throw InputError(where + ": the value is not a TOML value (" + std::string(e.description()) + ")");
    // A number TOML cannot hold (1e999) is not a string either.
    char* end = nullptr;
    const double num = std::strtod(value.c_str(), &end);
    if (end && *end == '\0' && end != value.c_str())
      throw InputError(where + ": " + value + " is not a finite number" + (std::isfinite(num) ? "" : " (it overflows a double)"));
    // A bare word with a backslash is not a valid TOML string either (found by fuzz_scene:
    // the uncaught parse error terminated glint).
    try {
      snippet = toml::parse("v = \"" + value + "\"", where);
    } catch (const toml::parse_error& e2) {
      throw InputError(where + ": the value is not a TOML value (" + std::string(e2.description()) + ")");
    }
  }
  // Walk the dotted key; "sensors[1].name" indexes an array of tables.
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw InputError(where + ": empty component in key \"" + key + "\"");
    parts.push_back(p);
  }
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    std::string p = parts[i];
    std::optional<std::size_t> index;
    if (auto lb = p.find('['); lb != std::string::npos && p.back() == ']') {
      const std::string digits = p.substr(lb + 1, p.size() - lb - 2);
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9)
        throw InputError(where + ": bad index in \"" + p + "\" (an index is a whole number >= 0)");
      index = std::stoul(digits);
      p = p.substr(0, lb);
    }
    toml::node* n = t->get(p);
    if (index) {
      toml::array* a = n ? n->as_array() : nullptr;
      if (!a || *index >= a->size() || !a->get(*index)->is_table()) {
        throw InputError(where + ": " + p + "[" + std::to_string(*index) + "] is not a table of the scene");
      }
      t = a->get(*index)->as_table();
      continue;
    }
    if (!n) {
      t->insert(p, toml::table{});
      n = t->get(p);
    }
    if (!n->is_table()) throw InputError(where + ": " + p + " is not a table");
    t = n->as_table();
  }
  toml::node* v = snippet.get("v");
  v->visit([&](auto& val) { t->insert_or_assign(parts.back(), std::move(val)); });
}

}  // namespace glint::scenes::detail
