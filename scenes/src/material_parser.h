#pragma once
// Material tables of a scene file ([material], [materials.NAME], board.material, a mixture's
// components): docs/scene-format.md, "Materials". Internal to glint_scenes.
#include <optional>
#include <string>
#include <vector>

#include "glint/scenes/scene_desc.h"
#include "toml_reader.h"

namespace glint::scenes::detail {

struct MaterialRules {
  std::string sceneFile;  // relative file paths resolve against its folder
  // Object-style rules: phong needs its exponent, keys the model does not use are warned
  // about. Otherwise (the board) phong's exponent defaults to 50 and nothing is warned.
  bool strict = true;
  std::optional<double> autoHalfAngle_deg;  // what half_angle_deg = "auto" resolves to
  std::string autoUnavailable;              // the error when it cannot ("needs an icositetrahedron ...")
};

// The keys a material table may hold.
const std::vector<const char*>& materialKeys();

// Reads one material table over the defaults `m`. Measured tables are loaded here, so a bad
// file is reported against its key. Appends warnings.
MaterialDesc parseMaterial(const TableReader& r, MaterialDesc m, const MaterialRules& rules,
                           std::vector<std::string>& warnings);

}  // namespace glint::scenes::detail
