#include "material_parser.h"

#include <filesystem>
#include <fstream>

#include "glint/optics/measured.h"

namespace glint::scenes::detail {

namespace {

void ignored(const TableReader& r, const char* key, const std::string& model, std::vector<std::string>& warnings) {
  if (const toml::node* n = r.get(key)) {
    warnings.push_back(r.where(*n) + r.name(key) + " is ignored for model = \"" + model + "\"");
  }
}

// model = "measured": the table named by `file`, loaded now.
void measured(const TableReader& r, MaterialDesc& m, const MaterialRules& rules, std::vector<std::string>& warnings) {
  const toml::node& n = r.require("file", "model = \"measured\"");
  m.file = r.string(n, "file");
  std::filesystem::path p(m.file);
  if (p.is_relative()) p = std::filesystem::path(rules.sceneFile).parent_path() / p;
  m.filePath = p.lexically_normal().string();
  std::error_code ec;
  const auto st = std::filesystem::status(m.filePath, ec);
  if (ec || st.type() == std::filesystem::file_type::not_found) r.fail(n, "file", "cannot open \"" + m.filePath + "\" (no such file)");
  if (st.type() != std::filesystem::file_type::regular) r.fail(n, "file", "\"" + m.filePath + "\" is not a regular file");
  try {
    m.table = optics::MeasuredTable::load(m.filePath);
  } catch (const InputError& e) {
    r.fail(n, "file", std::string("is not a measured BRDF glint can read: ") + e.what());
  }
  m.reflectance = m.table->albedoNormal();
  if (m.table->albedoMax() > 1.0 + 1e-3) {
    warnings.push_back(r.where(n) + r.name("file") + ": the table reflects more light than it receives (directional albedo up to " +
                       fmtNum(m.table->albedoMax()) + ")");
  }
  for (const char* k : {"reflectance", "exponent", "half_angle_deg", "components"}) ignored(r, k, "measured", warnings);
}

// model = "mixture": components = [{ model = ..., weight = ..., ... }, ...].
void mixture(const TableReader& r, MaterialDesc& m, const MaterialRules& rules, std::vector<std::string>& warnings) {
  const toml::node& n = r.require("components", "model = \"mixture\"");
  const toml::array* a = n.as_array();
  if (!a || a->empty()) r.fail(n, "components", "must be a non-empty array of tables { model = ..., weight = ... }");
  double energy = 0.0;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const std::string key = "components[" + std::to_string(i) + "]";
    const toml::table* t = a->get(i)->as_table();
    if (!t) r.fail(*a->get(i), key, std::string("must be a table (got ") + typeName(*a->get(i)) + ")");
    std::vector<const char*> keys = materialKeys();
    keys.push_back("weight");
    const TableReader cr(*t, r.name(key), r.file(), keys);
    const toml::node& mn = cr.require("model");
    const std::string model = cr.string(mn, "model");
    if (model == "mirror" || model == "mixture") {
      cr.fail(mn, "model", "must be lambert, phong, cone or measured (a mixture's lobes are non-delta and not mixtures; got \"" +
                               model + "\")");
    }
    const toml::node& wn = cr.require("weight");
    const double w = cr.number(wn, "weight");
    cr.positive(wn, "weight", w);
    MaterialRules cRules = rules;
    cRules.strict = true;
    MaterialDesc c = parseMaterial(cr, MaterialDesc{}, cRules, warnings);
    c.name.clear();
    energy += w * (c.model == MaterialModel::Measured ? c.table->albedoMax() : c.reflectance);
    m.components.push_back(std::move(c));
    m.weights.push_back(w);
  }
  if (energy > 1.0 + 1e-12) {
    r.fail(n, "components", "reflect more light than they receive: the sum of weight x reflectance is " + fmtNum(energy) +
                                " (must be <= 1)");
  }
  m.reflectance = 0.0;
  for (std::size_t k = 0; k < m.components.size(); ++k) m.reflectance += m.weights[k] * m.components[k].reflectance;
  for (const char* k : {"reflectance", "exponent", "half_angle_deg", "file"}) ignored(r, k, "mixture", warnings);
}

void cone(const TableReader& r, MaterialDesc& m, const MaterialRules& rules) {
  const toml::node& n = r.require("half_angle_deg", "model = \"cone\"");
  if (n.is_string() && rules.strict) {
    const std::string s = r.string(n, "half_angle_deg");
    if (s != "auto") r.fail(n, "half_angle_deg", "must be a number of degrees or \"auto\" (got \"" + s + "\")");
    if (!rules.autoHalfAngle_deg) r.fail(n, "half_angle_deg", rules.autoUnavailable);
    m.halfAngleAuto = true;
    m.halfAngle_deg = *rules.autoHalfAngle_deg;
    return;
  }
  m.halfAngle_deg = r.number(n, "half_angle_deg");
  r.inRange(n, "half_angle_deg", m.halfAngle_deg, 0.0, true, 90.0, true);
}

}  // namespace

const std::vector<const char*>& materialKeys() {
  static const std::vector<const char*> k{"model", "reflectance", "exponent", "half_angle_deg", "file", "components"};
  return k;
}

MaterialDesc parseMaterial(const TableReader& r, MaterialDesc m, const MaterialRules& rules,
                           std::vector<std::string>& warnings) {
  std::string model = materialName(m.model);
  if (const toml::node* n = r.get("model")) {
    model = r.string(*n, "model");
    if (model == "lambert") m.model = MaterialModel::Lambert;
    else if (model == "mirror") m.model = MaterialModel::Mirror;
    else if (model == "phong") m.model = MaterialModel::Phong;
    else if (model == "cone") m.model = MaterialModel::Cone;
    else if (model == "measured") m.model = MaterialModel::Measured;
    else if (model == "mixture") m.model = MaterialModel::Mixture;
    else r.fail(*n, "model", "must be one of lambert, mirror, phong, cone, measured, mixture (got \"" + model + "\")");
  }
  if (m.model == MaterialModel::Measured) {
    measured(r, m, rules, warnings);
    return m;
  }
  if (m.model == MaterialModel::Mixture) {
    mixture(r, m, rules, warnings);
    return m;
  }
  for (const char* k : {"file", "components"}) ignored(r, k, model, warnings);
  if (const toml::node* n = r.get("reflectance")) {
    m.reflectance = r.number(*n, "reflectance");
    r.inRange(*n, "reflectance", m.reflectance, 0.0, false, 1.0, false);
  }
  if (m.model == MaterialModel::Phong && rules.strict) {
    const toml::node& n = r.require("exponent", "model = \"phong\"");
    m.exponent = r.number(n, "exponent");
    r.nonNegative(n, "exponent", m.exponent);
  } else if (const toml::node* n = r.get("exponent")) {
    if (rules.strict) {
      ignored(r, "exponent", model, warnings);
    } else {
      m.exponent = r.number(*n, "exponent");
      r.nonNegative(*n, "exponent", m.exponent);
    }
  }
  if (m.model == MaterialModel::Cone) {
    cone(r, m, rules);
  } else if (const toml::node* n = r.get("half_angle_deg")) {
    if (rules.strict) {
      ignored(r, "half_angle_deg", model, warnings);
    } else {
      m.halfAngle_deg = r.number(*n, "half_angle_deg");
      r.inRange(*n, "half_angle_deg", m.halfAngle_deg, 0.0, true, 90.0, true);
    }
  }
  return m;
}

}  // namespace glint::scenes::detail
