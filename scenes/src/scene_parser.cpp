#include "glint/scenes/scene_parser.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "material_parser.h"
#include "toml_reader.h"
#include "glint/optics/error.h"
#include "glint/scenes/polyhedra.h"
#include "glint/scenes/pose.h"
#include "glint/scenes/shapes.h"

namespace glint::scenes {

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

namespace {

using namespace detail;


double unitFactor(LengthUnit u) {
  switch (u) {
    case LengthUnit::Metre: return 1.0;
    case LengthUnit::Centimetre: return 100.0;
    case LengthUnit::Millimetre: return 1000.0;
  }
  return 1.0;
}

struct Parser {
  std::string file;
  LengthUnit units = LengthUnit::Metre;
  SceneDesc out;

  double len(double v) const { return toMetres(v, units); }
  // Lengths glint can represent meaningfully: |x| <= 1e6 m (and, for sizes, >= 1e-12 m).
  static constexpr double kMaxLength_m = 1e6, kMinSize_m = 1e-12;
  Vec3 lenVec(const TableReader& r, const toml::node& n, const std::string& key) const {
    const Vec3 v = len(r.vec3(n, key));
    if (!(v.cwiseAbs().maxCoeff() <= kMaxLength_m)) {
      r.fail(n, key, "is out of range (components must be within 1e6 m, got " + fmtNum(v.cwiseAbs().maxCoeff()) + " m)");
    }
    return v;
  }
  void sizeRange(const TableReader& r, const toml::node& n, const std::string& key, double metres) const {
    if (!(metres >= kMinSize_m && metres <= kMaxLength_m)) {
      r.fail(n, key, "is out of range (" + fmtNum(metres) + " m; sizes must be within 1e-12 m and 1e6 m)");
    }
  }
  Vec3 len(const Vec3& v) const { return Vec3(len(v.x()), len(v.y()), len(v.z())); }
  // A direction: scaled by its largest component before normalising, so that neither huge
  // nor tiny components overflow or underflow the norm.
  static Vec3 unitVector(const TableReader& r, const toml::node& n, const std::string& key) {
    const Vec3 v = r.vec3(n, key);
    const double big = v.cwiseAbs().maxCoeff();
    if (!(big > 0)) r.fail(n, key, "must not be the zero vector");
    return (v / big).normalized();
  }
  // A physical quantity that must be a normal positive double within [lo, hi] in SI after the
  // unit conversion (a subnormal area or an intensity near DBL_MAX breaks every estimate).
  static void magnitude(const TableReader& r, const toml::node& n, const std::string& key, double si, double lo, double hi,
                        const char* unit) {
    if (!(std::isnormal(si) && si >= lo && si <= hi))
      r.fail(n, key, "is out of range (" + fmtNum(si) + " " + unit + "; must be within " + fmtNum(lo) + " and " + fmtNum(hi) + " " +
                         unit + ")");
  }
  double area(double v) const {
    const double f = unitFactor(units);
    return v / (f * f);
  }

  // The value of `key` from the sensor's own table when it has it, else from the defaults.
  static std::pair<const TableReader*, const toml::node*> pickKey(const TableReader* own, const TableReader& defaults,
                                                                  const char* key) {
    if (own && own->has(key)) return {own, own->get(key)};
    if (defaults.has(key)) return {&defaults, defaults.get(key)};
    return {nullptr, nullptr};
  }

  // Emitter: the sensor's own table (if any) overrides the [emitter] defaults key by key.
  // A datasheet pattern (optics/pattern.h): an inline array of [angle_deg, value] pairs, or
  // the path of a CSV file (relative to the scene file) with the header angle_deg,value.
  std::shared_ptr<const optics::AngularPattern> pattern(const TableReader& t, const toml::node& n, const char* key = "pattern") {
    std::vector<std::pair<double, double>> rows;
    std::string where = t.where(n) + t.name(key);
    if (const toml::array* a = n.as_array()) {
      for (std::size_t i = 0; i < a->size(); ++i) {
        const toml::array* r = a->get(i)->as_array();
        if (!r || r->size() != 2) t.fail(*a->get(i), key, "rows must be [angle_deg, value] pairs");
        rows.push_back({t.number(*r->get(0), key), t.number(*r->get(1), key)});
      }
    } else if (n.is_string()) {
      std::filesystem::path p(n.as_string()->get());
      if (p.is_relative()) p = std::filesystem::path(file).parent_path() / p;
      const std::string path = p.lexically_normal().string();
      requireRegularFile(t, n, path, key);
      std::ifstream in(path);
      if (!in) t.fail(n, key, "cannot open pattern file \"" + path + "\"");
      std::string line;
      std::getline(in, line);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line != "angle_deg,value") t.fail(n, key, "file \"" + path + "\": the header must be angle_deg,value");
      for (std::size_t row = 2; std::getline(in, line); ++row) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty()) continue;
        const auto comma = line.find(',');
        char* e1 = nullptr;
        char* e2 = nullptr;
        const std::string a = line.substr(0, comma), b = comma == std::string::npos ? "" : line.substr(comma + 1);
        const double x = std::strtod(a.c_str(), &e1), y = std::strtod(b.c_str(), &e2);
        if (a.empty() || b.empty() || *e1 || *e2)
          throw InputError(path + ":" + std::to_string(row) + ": expected angle_deg,value (got \"" + line + "\")");
        rows.push_back({x, y});
      }
      where = path;
    } else {
      t.fail(n, key, "must be an array of [angle_deg, value] pairs or a CSV file's path");
    }
    return std::make_shared<const optics::AngularPattern>(optics::AngularPattern::fromTable(rows, where));
  }

  // pattern_90 (the plane phi = 90 deg of a two-plane datasheet) comes with pattern (the plane
  // phi = 0) in the same table.
  void planesGiven(const TableReader* own, const TableReader& defaults) {
    for (const TableReader* t : {own, &defaults})
      if (t && t->has("pattern_90") && !t->has("pattern"))
        t->fail(*t->get("pattern_90"), "pattern_90", "needs " + t->name("pattern") + " (the plane phi = 0) in the same table");
  }
  std::shared_ptr<const optics::AngularPattern> plane90(const TableReader& spec) {
    return spec.has("pattern_90") ? pattern(spec, *spec.get("pattern_90"), "pattern_90") : nullptr;
  }

  // cutoff_deg in (0, 90], and not 0 in radians (5e-324 deg is).
  template <class Pick>
  static double cutoffDeg(const Pick& pick) {
    auto [t, n] = pick("cutoff_deg");
    if (!n) return 90.0;
    const double c = t->number(*n, "cutoff_deg");
    t->inRange(*n, "cutoff_deg", c, 0.0, true, 90.0, false);
    if (!(degToRad(c) > 0)) t->fail(*n, "cutoff_deg", "must be in (0, 90] (got " + fmtNum(c) + ": 0 in radians)");
    return c;
  }

  // A table pattern is normalised over its cone (a receiver's too: the bidirectional
  // estimator samples it), so the cone must have a solid angle in doubles.
  template <class Pick>
  static void patternCone(const Pick& pick, double cutoff) {
    if (auto [t, n] = pick("cutoff_deg"); n && !(std::cos(degToRad(cutoff)) < 1.0))
      t->fail(*n, "cutoff_deg", "leaves the pattern no solid angle (cos(cutoff) is 1 in double precision; got " + fmtNum(cutoff) + ")");
  }

  optics::EmitterModel emitter(const TableReader* own, const TableReader& defaults) {
    auto pick = [&](const char* key) { return pickKey(own, defaults, key); };
    for (const TableReader* t : {own, &defaults}) {
      if (t && t->has("exponent") && t->has("half_angle_deg")) {
        t->fail(*t->get("half_angle_deg"), "half_angle_deg", "cannot be given together with " + t->name("exponent"));
      }
      for (const char* k : {"exponent", "half_angle_deg"})
        if (t && t->has("pattern") && t->has(k)) t->fail(*t->get("pattern"), "pattern", std::string("cannot be given together with ") + t->name(k));
    }
    planesGiven(own, defaults);
    // The angular spec comes as a whole from the most specific table that gives one.
    const TableReader* spec =
        (own && (own->has("exponent") || own->has("half_angle_deg") || own->has("pattern"))) ? own : &defaults;
    double m = 1.0;
    if (spec->has("exponent")) {
      const toml::node& n = *spec->get("exponent");
      m = spec->number(n, "exponent");
      spec->nonNegative(n, "exponent", m);
    } else if (spec->has("half_angle_deg")) {
      const toml::node& n = *spec->get("half_angle_deg");
      const double h = spec->number(n, "half_angle_deg");
      spec->inRange(n, "half_angle_deg", h, 0.0, true, 90.0, true);
      m = optics::EmitterModel::exponentFromHalfAngle(degToRad(h));
      if (!std::isfinite(m)) spec->fail(n, "half_angle_deg", "is too small: the exponent m = -ln 2 / ln cos(half angle) is beyond the doubles (got " + fmtNum(h) + ")");
    }
    double i0 = 1.0, cutoff = 90.0, radius = 0.0;
    if (auto [t, n] = pick("intensity"); n) {
      i0 = t->number(*n, "intensity");
      t->positive(*n, "intensity", i0);
      magnitude(*t, *n, "intensity", i0, 1e-30, 1e30, "W/sr");
    }
    cutoff = cutoffDeg(pick);
    if (auto [t, n] = pick("radius"); n) {
      radius = t->number(*n, "radius");
      t->nonNegative(*n, "radius", radius);
      if (radius > 0) sizeRange(*t, *n, "radius", len(radius));
    }
    if (spec->has("pattern")) {
      patternCone(pick, cutoff);
      return optics::EmitterModel(i0, pattern(*spec, *spec->get("pattern")), degToRad(cutoff), len(radius), plane90(*spec));
    }
    return optics::EmitterModel(i0, m, degToRad(cutoff), len(radius));
  }

  optics::ReceiverModel receiver(const TableReader* own, const TableReader& defaults) {
    auto pick = [&](const char* key) { return pickKey(own, defaults, key); };
    double a = 0.0, n = 1.0, cutoff = 90.0, resp = 1.0;
    bool haveArea = false;
    if (auto [t, node] = pick("area"); node) {
      a = t->number(*node, "area");
      t->positive(*node, "area", a);
      a = area(a);
      magnitude(*t, *node, "area", a, 1e-24, 1e12, "m^2");
      haveArea = true;
    }
    if (!haveArea) a = 1e-6;  // default aperture: 1 mm^2
    for (const TableReader* t : {own, &defaults})
      if (t && t->has("pattern") && t->has("exponent")) t->fail(*t->get("pattern"), "pattern", "cannot be given together with " + t->name("exponent"));
    planesGiven(own, defaults);
    const TableReader* spec = (own && (own->has("exponent") || own->has("pattern"))) ? own : &defaults;
    if (spec->has("exponent")) {
      const toml::node& node = *spec->get("exponent");
      n = spec->number(node, "exponent");
      spec->nonNegative(node, "exponent", n);
    }
    cutoff = cutoffDeg(pick);
    if (auto [t, node] = pick("responsivity"); node) {
      resp = t->number(*node, "responsivity");
      t->positive(*node, "responsivity", resp);
      magnitude(*t, *node, "responsivity", resp, 1e-30, 1e30, "A/W");
    }
    if (spec->has("pattern")) {
      patternCone(pick, cutoff);
      if (auto p90 = plane90(*spec)) return optics::ReceiverModel(a, pattern(*spec, *spec->get("pattern")), p90, degToRad(cutoff), resp);
      return optics::ReceiverModel(a, pattern(*spec, *spec->get("pattern")), degToRad(cutoff), resp);
    }
    return optics::ReceiverModel(a, n, degToRad(cutoff), resp);
  }

  void parse(const toml::table& root) {
    TableReader top(root, "", file,
                    {"units", "emitter", "receiver", "sensors", "emitters", "receivers", "pairs", "object", "objects", "material", "materials", "positions", "simulation", "noise", "readout", "board", "cover", "gap", "calibration"});
    if (auto n = top.get("units")) {
      const std::string u = top.string(*n, "units");
      auto pu = parseLengthUnit(u);
      if (!pu) top.fail(*n, "units", "must be \"m\", \"cm\" or \"mm\" (got \"" + u + "\")");
      units = *pu;
    }
    out.units = units;

    static const toml::table kEmpty;
    const toml::table& emT = top.has("emitter") ? top.subtable(*top.get("emitter"), "emitter") : kEmpty;
    const toml::table& reT = top.has("receiver") ? top.subtable(*top.get("receiver"), "receiver") : kEmpty;
    TableReader emDefaults(emT, "emitter", file, {"intensity", "exponent", "half_angle_deg", "cutoff_deg", "radius", "pattern", "pattern_90"});
    TableReader reDefaults(reT, "receiver", file, {"area", "exponent", "cutoff_deg", "responsivity", "pattern", "pattern_90"});
    // Validate the defaults even when every sensor overrides them.
    emitter(nullptr, emDefaults);
    receiver(nullptr, reDefaults);

    parseSensors(top, emDefaults, reDefaults);
    parseObject(top);
    parseMaterial(top);
    parsePositions(top);
    checkPositionsAvoidSensors();
    parseStudySweeps(top);
    parseSimulation(top);
    parseNoise(top);
    parseReadout(top);
    parseBoard(top);
    parseCover(top);
    warnUnusedMaterials();
    if (out.simulation.bidirectional)
      if (const std::string why = bidirectionalObstacle(out); !why.empty())
        throw InputError(out.simulation.estimatorWhere + ": bidirectional needs reciprocal diffuse surfaces (lambert, phong or mixtures of them), no [cover] and no fixed [[objects]], but " + why);
  }

  void parseCover(const TableReader& top) {
    const toml::node* cn = top.get("cover");
    if (!cn) return;
    TableReader r(top.subtable(*cn, "cover"), "cover", file, {"elevation", "thickness", "index", "size", "center", "normal"});
    CoverDesc c;
    const toml::node& en = r.require("elevation");
    c.elevation_m = len(r.number(en, "elevation"));
    sizeRange(r, en, "elevation", c.elevation_m);
    const toml::node& tn = r.require("thickness");
    c.thickness_m = len(r.number(tn, "thickness"));
    sizeRange(r, tn, "thickness", c.thickness_m);
    if (auto n = r.get("index")) {
      c.index = r.number(*n, "index");
      r.inRange(*n, "index", c.index, 1.0, false, 10.0, false);
    }
    if (auto n = r.get("size")) {
      const toml::array* a = n->as_array();
      if (!a || a->size() != 2) r.fail(*n, "size", "must be [width, length]");
      c.width_m = len(r.number(*a->get(0), "size[0]"));
      c.length_m = len(r.number(*a->get(1), "size[1]"));
      sizeRange(r, *a->get(0), "size[0]", c.width_m);
      sizeRange(r, *a->get(1), "size[1]", c.length_m);
    } else if (out.board) {
      c.width_m = out.board->width_m;
      c.length_m = out.board->height_m;
    }
    Vec3 ctr = Vec3::Zero();
    for (const auto& s : out.sensors) ctr += s.position_m;
    c.center_m = out.board ? out.board->center_m : ctr / double(out.sensors.size());
    if (auto n = r.get("center")) c.center_m = lenVec(r, *n, "center");
    c.normal = sensorPlaneNormal(out.sensors);
    if (auto n = r.get("normal")) {
      c.normal = unitVector(r, *n, "normal");
    }
    if (out.material.model == MaterialModel::Mirror) {
      out.warnings.push_back(r.whereTable() + "cover: a mirror object under a window has no deterministic glint; it is "
                                              "estimated by counting rays on the receivers' apertures (noisy: raise "
                                              "simulation.samples or use --target-rel-error)");
    }
    out.cover = c;
  }

  // The rules of the object's materials: "auto" cone angles from its polyhedron.
  MaterialRules objectRules() const { return objectRules(out.object.shape); }
  MaterialRules objectRules(const Shape& k) const {
    MaterialRules rules;
    rules.sceneFile = file;
    if (const auto a = adjacentFaceAngle(k)) {
      rules.autoHalfAngle_deg = radToDeg(*a);
    } else {
      rules.autoUnavailable = std::string("= \"auto\" needs an icositetrahedron object (got shape = \"") + shapeName(k) + "\")";
    }
    return rules;
  }

  // [materials.NAME] tables, each a material the object or the board names.
  void parseNamedMaterials(const TableReader& top) {
    const toml::node* mn = top.get("materials");
    if (!mn) return;
    const toml::table& t = top.subtable(*mn, "materials");
    const std::vector<std::string> names = TableReader::keysOf(t);
    const TableReader all(t, "materials", file, names);
    for (const auto& n : names) {
      const TableReader r(all.subtable(*all.get(n), n), "materials." + n, file, materialKeys());
      MaterialDesc m = detail::parseMaterial(r, MaterialDesc{}, objectRules(), out.warnings);
      m.name = n;
      m_named.emplace(n, std::move(m));
    }
  }

  // A material given by name: one of the [materials.NAME] tables.
  MaterialDesc namedMaterial(const TableReader& r, const toml::node& n, const std::string& key) {
    const std::string name = r.string(n, key);
    auto it = m_named.find(name);
    if (it == m_named.end()) {
      std::string known;
      for (const auto& [k, v] : m_named) known += (known.empty() ? "" : ", ") + k;
      r.fail(n, key, "names no [materials." + name + "] table" + (known.empty() ? std::string(" (the scene defines none)") : " (defined: " + known + ")"));
    }
    m_used.insert(name);
    return it->second;
  }

  void parseBoard(const TableReader& top) {
    const toml::node* bn = top.get("board");
    if (!bn) return;
    TableReader r(top.subtable(*bn, "board"), "board", file, {"size", "center", "normal", "depth", "material"});
    BoardDesc b;
    const toml::node& sz = r.require("size");
    const toml::array* a = sz.as_array();
    if (!a || a->size() != 2) r.fail(sz, "size", "must be [width, height]");
    const double w = r.number(*a->get(0), "size[0]"), h = r.number(*a->get(1), "size[1]");
    r.positive(*a->get(0), "size[0]", w);
    r.positive(*a->get(1), "size[1]", h);
    b.width_m = len(w);
    b.height_m = len(h);
    sizeRange(r, *a->get(0), "size[0]", b.width_m);
    sizeRange(r, *a->get(1), "size[1]", b.height_m);
    Vec3 c = Vec3::Zero();
    for (const auto& s : out.sensors) c += s.position_m;
    b.center_m = c / double(out.sensors.size());
    if (auto n = r.get("center")) b.center_m = lenVec(r, *n, "center");
    b.normal = sensorPlaneNormal(out.sensors);
    if (auto n = r.get("normal")) {
      b.normal = unitVector(r, *n, "normal");
    }
    if (auto n = r.get("depth")) {
      const double d = r.number(*n, "depth");
      r.nonNegative(*n, "depth", d);
      b.depth_m = len(d);
    }
    MaterialDesc m;
    m.model = MaterialModel::Lambert;
    m.reflectance = 0.1;
    if (auto n = r.get("material")) {
      if (n->is_string()) {
        m = namedMaterial(r, *n, "material");
      } else {
        TableReader mr(r.subtable(*n, "material"), "board.material", file, materialKeys());
        MaterialRules rules;
        rules.sceneFile = file;
        rules.strict = false;
        m = detail::parseMaterial(mr, m, rules, out.warnings);
      }
    }
    b.material = m;
    out.board = b;
  }

  void parseReadout(const TableReader& top) {
    const toml::node* nn = top.get("readout");
    if (!nn) return;
    TableReader r(top.subtable(*nn, "readout"), "readout", file, {"offset_counts", "watts_per_count", "saturation_counts"});
    SceneDesc::Readout ro;
    if (auto n = r.get("offset_counts")) {
      ro.offsetCounts = r.number(*n, "offset_counts");
      if (!(std::abs(ro.offsetCounts) <= 1e15)) r.fail(*n, "offset_counts", "must be within -1e15 and 1e15 counts (got " + fmtNum(ro.offsetCounts) + ")");
    }
    const toml::node* w = &r.require("watts_per_count", "[readout]");
    ro.wattsPerCount = r.number(*w, "watts_per_count");
    r.positive(*w, "watts_per_count", ro.wattsPerCount);
    magnitude(r, *w, "watts_per_count", ro.wattsPerCount, 1e-30, 1e30, "W");
    if (auto n = r.get("saturation_counts")) {
      const double s = r.number(*n, "saturation_counts");
      if (!(s > ro.offsetCounts) || !(s <= 1e15))
        r.fail(*n, "saturation_counts", "must be above offset_counts and at most 1e15 counts (got " + fmtNum(s) + ")");
      ro.saturationCounts = s;
    }
    out.readout = ro;
  }

  void parseNoise(const TableReader& top) {
    const toml::node* nn = top.get("noise");
    if (!nn) return;
    TableReader r(top.subtable(*nn, "noise"), "noise", file,
                  {"integration_time_s", "responsivity", "shot", "ambient_irradiance_W_m2", "dark_current_A",
                   "read_noise_e", "adc_bits", "adc_full_scale_W"});
    optics::NoiseModel m;
    // Magnitudes within which the electron count (R (P + E A) + I_d) t / q and the reading
    // stay finite for every power the scene can produce (an integration time of 1e300 s made
    // every reading NaN).
    if (auto n = r.get("integration_time_s")) {
      m.integrationTime_s = r.number(*n, "integration_time_s");
      r.positive(*n, "integration_time_s", m.integrationTime_s);
      magnitude(r, *n, "integration_time_s", m.integrationTime_s, 1e-15, 1e9, "s");
    }
    if (auto n = r.get("responsivity")) {
      m.photodiodeResponsivity_A_W = r.number(*n, "responsivity");
      r.positive(*n, "responsivity", m.photodiodeResponsivity_A_W);
      magnitude(r, *n, "responsivity", m.photodiodeResponsivity_A_W, 1e-30, 1e30, "A/W");
    }
    if (auto n = r.get("shot")) {
      if (!n->is_boolean()) r.fail(*n, "shot", std::string("must be true or false (got ") + typeName(*n) + ")");
      m.shot = n->as_boolean()->get();
    }
    auto nonneg = [&](const char* key, double& v, const char* unit) {
      if (auto n = r.get(key)) {
        v = r.number(*n, key);
        r.nonNegative(*n, key, v);
        if (v > 1e30) r.fail(*n, key, "is out of range (" + fmtNum(v) + " " + unit + "; must be at most 1e+30 " + unit + ")");
      }
    };
    nonneg("ambient_irradiance_W_m2", m.ambientIrradiance_W_m2, "W/m^2");
    nonneg("dark_current_A", m.darkCurrent_A, "A");
    nonneg("read_noise_e", m.readNoise_e, "electrons");
    if (auto n = r.get("adc_bits")) {
      const auto b = r.integer(*n, "adc_bits");
      if (b < 0 || b > 32) r.fail(*n, "adc_bits", "must be in [0, 32] (got " + std::to_string(b) + ")");
      m.adcBits = int(b);
    }
    if (auto n = r.get("adc_full_scale_W")) {
      m.adcFullScale_W = r.number(*n, "adc_full_scale_W");
      r.positive(*n, "adc_full_scale_W", m.adcFullScale_W);
      magnitude(r, *n, "adc_full_scale_W", m.adcFullScale_W, 1e-30, 1e30, "W");
    }
    if (m.adcBits > 0 && !(m.adcFullScale_W > 0)) r.missing("adc_full_scale_W", "adc_bits > 0");
    out.noise = m;
  }

  // The ideal models are singular where the reference point sits on an emitter or a
  // receiver; such a sweep is bad input. Grids are checked by the nearest node.
  void checkPositionsAvoidSensors() { checkAvoidSensors(out.positions, m_positionsWhere, m_positionsKey); }
  // key: the sweep's table ("positions", "gap", "calibration"), or object.position.
  void checkAvoidSensors(const PositionSet& ps, const std::string& where, const std::string& key) {
    auto fail = [&](std::size_t i, const SensorDesc& s) {
      throw InputError(where + key + ": position " + std::to_string(i) + " " + pointIn(ps.at(i), out.units) + " coincides with a sensor (" +
                       s.name + "): the models are singular there");
    };
    for (const auto& s : out.sensors)
      for (const Vec3& q : {s.emitterPosition(), s.receiverPosition()}) {
        if (!ps.isGrid()) {
          for (std::size_t i = 0; i < ps.size(); ++i)
            if ((ps.at(i) - q).norm() <= 1e-12) fail(i, s);
          continue;
        }
        const auto& st = ps.gridSteps();
        const Vec3 lo = ps.gridMin_m(), hi = ps.gridMax_m();
        std::size_t idx[3];
        for (int a = 0; a < 3; ++a) {
          const auto n = st[static_cast<std::size_t>(a)];
          const double t = (n > 1 && hi[a] > lo[a]) ? (q[a] - lo[a]) / (hi[a] - lo[a]) * static_cast<double>(n - 1) : 0.0;
          idx[a] = static_cast<std::size_t>(std::clamp(std::llround(t), 0LL, static_cast<long long>(n - 1)));
        }
        const std::size_t i = idx[0] + static_cast<std::size_t>(st[0]) * (idx[1] + static_cast<std::size_t>(st[1]) * idx[2]);
        if ((ps.at(i) - q).norm() <= 1e-12) fail(i, s);
      }
  }

  // [[sensors]] (co-located pairs), [[emitters]] and [[receivers]] (lone parts), then `pairs`.
  void parseSensors(const TableReader& top, const TableReader& emDefaults, const TableReader& reDefaults) {
    const toml::node* sn = top.get("sensors");
    const bool separate = top.has("emitters") || top.has("receivers");
    if (!sn && !separate)
      throw InputError(file + ": sensors is required (at least three [[sensors]] tables, or [[emitters]] and [[receivers]])");
    std::map<std::string, std::string> names;                     // name -> "sensors[i]"
    std::map<std::array<double, 3>, std::size_t> positions[3];  // per part: linear in the count, not quadratic
    for (const auto& [key, part] : {std::pair<const char*, SensorPart>{"sensors", SensorPart::Both},
                                    {"emitters", SensorPart::Emitter}, {"receivers", SensorPart::Receiver}}) {
      const toml::node* node = top.get(key);
      if (!node) continue;
      const toml::array* arr = node->as_array();
      if (!arr || !arr->is_array_of_tables())
        top.fail(*node, key, std::string("must be an array of tables ([[") + key + "]])");
      for (std::size_t i = 0; i < arr->size(); ++i)
        parseElement(*arr->get(i)->as_table(), key + ("[" + std::to_string(i) + "]"), part, names,
                     positions[static_cast<int>(part)], emDefaults, reDefaults);
    }
    if (!separate && out.sensors.size() < 3) {
      throw InputError(whereOf(sn->source(), file) + "sensors: at least three sensors are needed (got " +
                       std::to_string(out.sensors.size()) + ")");
    }
    parsePairs(top);
    if (out.pairCount() < 3) {
      const toml::node* pn = top.get("pairs");
      throw InputError((pn ? top.where(*pn) : file + ": ") + "pairs: at least three measured (emitter, receiver) pairs are needed (got " +
                       std::to_string(out.pairCount()) + ")");
    }
    checkPlanarity();
  }

  void parseElement(const toml::table& t, const std::string& prefix, SensorPart part, std::map<std::string, std::string>& names,
                    std::map<std::array<double, 3>, std::size_t>& positions, const TableReader& emDefaults,
                    const TableReader& reDefaults) {
    static const std::vector<const char*> kSensor = {"name", "position", "normal", "emitter_offset", "receiver_offset", "emitter", "receiver"};
    static const std::vector<const char*> kEmitter = {"name", "position", "normal", "intensity", "exponent", "half_angle_deg", "cutoff_deg", "radius", "pattern", "pattern_90"};
    static const std::vector<const char*> kReceiver = {"name", "position", "normal", "area", "exponent", "cutoff_deg", "responsivity", "pattern", "pattern_90"};
    const auto& allowed = part == SensorPart::Both ? kSensor : part == SensorPart::Emitter ? kEmitter : kReceiver;
    TableReader r(t, prefix, file, allowed);
    SensorDesc s;
    s.part = part;
    s.line = static_cast<int>(t.source().begin.line);
    const toml::node& nameNode = r.require("name");
    s.name = r.string(nameNode, "name");
    checkName(r, nameNode, s.name);
    if (auto it = names.find(s.name); it != names.end())
      r.fail(nameNode, "name", "duplicates the name of " + it->second + " (\"" + s.name + "\")");
    names[s.name] = prefix;
    s.position_m = lenVec(r, r.require("position"), "position");
    if (auto n = r.get("normal")) s.normal = unitVector(r, *n, "normal");
    std::optional<TableReader> ownEm, ownRe;
    if (part == SensorPart::Both) {
      if (auto n = r.get("emitter_offset")) s.emitterOffset_m = lenVec(r, *n, "emitter_offset");
      if (auto n = r.get("receiver_offset")) s.receiverOffset_m = lenVec(r, *n, "receiver_offset");
      if (auto n = r.get("emitter"))
        ownEm.emplace(r.subtable(*n, "emitter"), prefix + ".emitter", file,
                      std::initializer_list<const char*>{"intensity", "exponent", "half_angle_deg", "cutoff_deg", "radius", "pattern", "pattern_90"});
      if (auto n = r.get("receiver"))
        ownRe.emplace(r.subtable(*n, "receiver"), prefix + ".receiver", file,
                      std::initializer_list<const char*>{"area", "exponent", "cutoff_deg", "responsivity", "pattern", "pattern_90"});
    } else {
      // The part's own keys sit in its table, beside name, position and normal.
      (part == SensorPart::Emitter ? ownEm : ownRe).emplace(t, prefix, file, allowed);
    }
    s.emitter = emitter(ownEm ? &*ownEm : nullptr, emDefaults);
    s.receiver = receiver(ownRe ? &*ownRe : nullptr, reDefaults);
    const std::array<double, 3> key{s.position_m.x(), s.position_m.y(), s.position_m.z()};
    if (auto it = positions.find(key); it != positions.end()) {
      r.fail(r.require("position"), "position",
             "coincides with the position of " + std::string(part == SensorPart::Both ? "sensor" : part == SensorPart::Emitter ? "emitter" : "receiver") +
                 " \"" + out.sensors[it->second].name + "\"");
    }
    positions[key] = out.sensors.size();
    out.sensors.push_back(std::move(s));
  }

  void checkName(const TableReader& r, const toml::node& nameNode, const std::string& name) {
    if (name.empty()) r.fail(nameNode, "name", "must not be empty");
    if (name.find_first_of(",\"\n\r") != std::string::npos ||
        std::any_of(name.begin(), name.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; })) {
      std::string shown;
      for (char c : name) {
        const auto u = static_cast<unsigned char>(c);
        shown += u < 0x20 || u == 0x7f ? std::string("\\x") + "0123456789abcdef"[u >> 4] + "0123456789abcdef"[u & 15] : std::string(1, c);
      }
      r.fail(nameNode, "name", "must not contain commas, quotes, line breaks or control characters (got \"" + shown + "\")");
    }
  }

  // pairs = "all" (the default: every emitter with every receiver) or a list of
  // [emitter, receiver] names, each pair once.
  void parsePairs(const TableReader& top) {
    const toml::node* pn = top.get("pairs");
    if (!pn) return;
    if (pn->is_string()) {
      const std::string v = top.string(*pn, "pairs");
      if (v != "all") top.fail(*pn, "pairs", "must be \"all\" or a list of [emitter, receiver] names (got \"" + v + "\")");
      return;
    }
    const toml::array* arr = pn->as_array();
    if (!arr || arr->empty()) top.fail(*pn, "pairs", "must be \"all\" or a non-empty list of [emitter, receiver] names");
    const std::size_t n = out.sensors.size();
    out.pairMask.assign(n * n, 0);
    auto index = [&](const std::string& name) -> std::optional<std::size_t> {
      for (std::size_t i = 0; i < n; ++i)
        if (out.sensors[i].name == name) return i;
      return std::nullopt;
    };
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::node& item = *arr->get(i);
      const std::string key = "pairs[" + std::to_string(i) + "]";
      const toml::array* pr = item.as_array();
      if (!pr || pr->size() != 2 || !pr->get(0)->is_string() || !pr->get(1)->is_string())
        top.fail(item, key, std::string("must be [emitter, receiver], two names (got ") + typeName(item) + ")");
      const std::string en = pr->get(0)->as_string()->get(), rn = pr->get(1)->as_string()->get();
      const auto e = index(en), r = index(rn);
      if (!e) top.fail(item, key, "emitter \"" + en + "\" is not a sensor or emitter of the scene");
      if (!r) top.fail(item, key, "receiver \"" + rn + "\" is not a sensor or receiver of the scene");
      if (!out.sensors[*e].emits()) top.fail(item, key, "\"" + en + "\" is a receiver, not an emitter");
      if (!out.sensors[*r].receives()) top.fail(item, key, "\"" + rn + "\" is an emitter, not a receiver");
      unsigned char& m = out.pairMask[*e * n + *r];
      if (m) top.fail(item, key, "lists the pair " + en + " -> " + rn + " twice");
      m = 1;
    }
  }

  // A warning when the emitters and receivers are collinear or not in one plane (the
  // localisers assume a planar array): the plane of least squares through their centroid
  // (the covariance's smallest eigenvector), in time linear in the sensor count.
  void checkPlanarity() {
    std::vector<Vec3> pts;
    for (const auto& s : out.sensors) {
      pts.push_back(s.emitterPosition());
      pts.push_back(s.receiverPosition());
    }
    Vec3 lo = pts.front(), hi = pts.front(), c = Vec3::Zero();
    for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p), c += p;
    c /= double(pts.size());
    const double diam = (hi - lo).norm();
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : pts) cov += (p - c) * (p - c).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    if (!(es.eigenvalues()(1) > 1e-24 * es.eigenvalues()(2))) {
      out.warnings.push_back(file + ": sensors: all emitters and receivers lie on one line; the localisers need a planar, non-collinear array");
      return;
    }
    const Vec3 normal = es.eigenvectors().col(0);
    double worst = 0.0;
    std::string worstName;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const double d = std::abs((pts[k] - c).dot(normal));
      if (d > worst) worst = d, worstName = out.sensors[k / 2].name;
    }
    if (worst > 1e-9 * diam) {
      out.warnings.push_back(file + ": sensors: emitters and receivers are not all in one plane (" + worstName + " is " +
                             fmtNum(worst) + " m off the plane); the localisers assume a planar array");
    }
  }


  // object.pose = "NAME" or a table { base = "NAME", JOINT = [x, y, z] (degrees), ... }.
  void parsePose(const TableReader& r, ObjectDesc& o) {
    const toml::node* pn = r.get("pose");
    if (!pn) return;
    o.poseWhere = r.where(*pn) + r.prefix() + ".";
    auto named = [&](const TableReader& t, const toml::node& n, const std::string& key) {
      const std::string name = t.string(n, key);
      const auto& all = namedPoses();
      if (std::find(all.begin(), all.end(), name) == all.end()) {
        t.fail(n, key, "must be one of " + namedPoseList() + " (got \"" + name + "\")");
      }
      return name;
    };
    if (pn->is_string()) {
      o.poseName = named(r, *pn, "pose");
      return;
    }
    const toml::table& t = r.subtable(*pn, "pose");
    const std::vector<std::string> keys = TableReader::keysOf(t);
    const TableReader pr(t, r.name("pose"), file, keys);
    for (const auto& k : keys) {
      const toml::node& n = *pr.get(k);
      if (k == "base") {
        o.poseName = named(pr, n, "base");
        continue;
      }
      const Vec3 deg = pr.vec3(n, k);
      if (!(deg.cwiseAbs().maxCoeff() <= 360.0)) pr.fail(n, k, "must be rotations within [-360, 360] degrees");
      o.poseRotations_deg.push_back({k, deg});
    }
  }

  // [object], or [[objects]]: one tracked object (tracked = true, default the first) and the
  // others fixed in the world at their position.
  void parseObject(const TableReader& top) {
    const toml::node* on = top.get("object");
    const toml::node* ln = top.get("objects");
    if (on && ln) {
      std::string other = whereOf(sourceOf(*on), file);
      other.resize(other.size() - 2);
      top.fail(*ln, "objects", "cannot be given together with [object] (" + other + "); use one of them");
    }
    if (!on && !ln) throw InputError(file + ": object is required (an [object] table or [[objects]] tables)");
    if (on) {
      const TableReader r(top.subtable(*on, "object"), "object", file, objectKeys());
      m_entries.push_back(parseObjectTable(r, out.object));
      m_objectWhere = r.whereTable();
      return;
    }
    const toml::array* a = ln->as_array();
    if (!a || !a->is_array_of_tables() || a->empty()) top.fail(*ln, "objects", "must be an array of tables ([[objects]])");
    std::vector<ObjectDesc> objs(a->size());
    std::optional<std::size_t> tracked;
    for (std::size_t i = 0; i < a->size(); ++i) {
      const TableReader r(*a->get(i)->as_table(), "objects[" + std::to_string(i) + "]", file, objectListKeys());
      m_entries.push_back(parseObjectTable(r, objs[i]));
      const toml::node* tn = r.get("tracked");
      if (!tn) continue;
      if (!tn->is_boolean()) r.fail(*tn, "tracked", std::string("must be true or false (got ") + typeName(*tn) + ")");
      if (!tn->as_boolean()->get()) continue;
      if (tracked) r.fail(*tn, "tracked", "= true, but objects[" + std::to_string(*tracked) + "] is tracked already (one object is tracked)");
      tracked = i;
    }
    out.objectList = true;
    out.trackedIndex = tracked.value_or(0);
    out.object = objs[out.trackedIndex];
    m_objectWhere = m_entries[out.trackedIndex].where;
    for (std::size_t i = 0; i < objs.size(); ++i) {
      if (i == out.trackedIndex) continue;
      if (!m_entries[i].havePosition) {
        throw InputError(m_entries[i].where + m_entries[i].prefix + ".position is required (a fixed object stands at its position "
                         "for the whole sweep; only the tracked object moves)");
      }
      out.fixedObjects.push_back(FixedObjectDesc{objs[i], MaterialDesc{}, i, m_entries[i].where + m_entries[i].prefix + "."});
    }
  }

  // What parseMaterial needs of each object table after the named materials are known.
  struct ObjectEntry {
    const toml::table* table = nullptr;
    std::string prefix, where;                // "objects[1]", "scene.toml:L:C: "
    const toml::node* material = nullptr;     // PREFIX.material = "NAME"
    const toml::node* materialMap = nullptr;  // PREFIX.material_map
    bool havePosition = false;
  };

  ObjectEntry parseObjectTable(const TableReader& r, ObjectDesc& o) {
    ObjectEntry e{&r.table(), r.prefix(), r.whereTable(), r.get("material"), nullptr, false};
    if (e.material && !e.material->is_string()) {
      r.fail(*e.material, "material", std::string("must be the name of a [materials.NAME] table (got ") + typeName(*e.material) + ")");
    }
    const toml::node& shapeNode = r.require("shape");
    const std::string shape = r.string(shapeNode, "shape");
    const auto named = shapeNamed(shape, 0.0);
    if (!named) r.fail(shapeNode, "shape", "must be one of " + shapeNames() + " (got \"" + shape + "\")");
    o.shape = *named;
    if (auto n = r.get("scale")) {
      o.scale = r.number(*n, "scale");
      r.positive(*n, "scale", o.scale);
      if (!(o.scale >= 1e-9 && o.scale <= 1e9)) r.fail(*n, "scale", "must be within 1e-9 and 1e9 (got " + fmtNum(o.scale) + ")");
    }
    if (!isMesh(o.shape)) {
      const toml::node& rn = r.require("radius", "shape = \"" + shape + "\"");
      const double rad = r.number(rn, "radius");
      r.positive(rn, "radius", rad);
      o.shape = *shapeNamed(shape, len(rad) * o.scale);
      sizeRange(r, rn, "radius", o.radius_m());
      for (const char* k : {"mesh", "mesh_units", "pose", "material_map"}) {
        if (r.has(k)) out.warnings.push_back(r.where(*r.get(k)) + r.name(k) + " is ignored for shape = \"" + shape + "\"");
      }
    } else {
      const toml::node& mn = r.require("mesh", "shape = \"mesh\"");
      o.mesh = r.string(mn, "mesh");
      o.meshWhere = r.where(mn) + r.name("mesh");
      resolveMesh(r, mn, o);
      parsePose(r, o);
      e.materialMap = r.get("material_map");
      if (auto n = r.get("mesh_units")) {
        const std::string u = r.string(*n, "mesh_units");
        auto pu = parseLengthUnit(u);
        if (!pu) r.fail(*n, "mesh_units", "must be \"m\", \"cm\" or \"mm\" (got \"" + u + "\")");
        o.meshUnit_m = 1.0 / unitFactor(*pu);
      }
      if (r.has("radius")) out.warnings.push_back(r.where(*r.get("radius")) + r.name("radius") + " is ignored for shape = \"mesh\"");
    }
    if (auto n = r.get("position")) {
      o.position_m = lenVec(r, *n, "position");
      e.havePosition = true;
    }
    if (auto n = r.get("rotation_deg")) o.rotation_deg = r.vec3(*n, "rotation_deg");
    if (auto n = r.get("anchor")) {
      const std::string a = r.string(*n, "anchor");
      if (a == "centroid") o.anchor = Anchor::Centroid;
      else if (a == "origin") o.anchor = Anchor::Origin;
      else if (a == "bbox-center") o.anchor = Anchor::BBoxCenter;
      else r.fail(*n, "anchor", "must be one of centroid, origin, bbox-center (got \"" + a + "\")");
    }
    return e;
  }

  // A mesh is read from a regular file: a FIFO would block the run, a folder is no mesh.
  static void requireRegularFile(const TableReader& r, const toml::node& mn, const std::string& path, const std::string& key = "mesh") {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || st.type() == std::filesystem::file_type::not_found) return;  // reported as "cannot open" below
    if (st.type() == std::filesystem::file_type::directory) r.fail(mn, key, "\"" + path + "\" is a folder, not a " + key + " file");
    if (st.type() != std::filesystem::file_type::regular)
      r.fail(mn, key, "\"" + path + "\" is not a regular file (a pipe or a device cannot be read as a " + key + ")");
  }

  void resolveMesh(const TableReader& r, const toml::node& mn, ObjectDesc& o) {
    if (o.mesh.rfind("hand:", 0) == 0) {
      const std::string side = o.mesh.substr(5);
      if (side != "left" && side != "right") {
        r.fail(mn, "mesh", "names an unknown built-in asset \"" + o.mesh + "\" (built-ins: hand:left, hand:right)");
      }
      o.meshPath = builtinHandPath(side);
      if (!std::filesystem::exists(o.meshPath)) {
        r.fail(mn, "mesh", "built-in asset \"" + o.mesh + "\" is missing (" + o.meshPath +
                               "); run scripts/fetch-assets.sh or set GLINT_ASSETS");
      }
      requireRegularFile(r, mn, o.meshPath);
      return;
    }
    std::filesystem::path p(o.mesh);
    if (p.is_relative()) p = std::filesystem::path(file).parent_path() / p;
    o.meshPath = p.lexically_normal().string();
    requireRegularFile(r, mn, o.meshPath);
    std::ifstream probe(o.meshPath, std::ios::binary);
    if (!probe) r.fail(mn, "mesh", "cannot open mesh file \"" + o.meshPath + "\"");
  }

  // An object's material: PREFIX.material = "NAME" (a [materials.NAME] table) or the
  // [material] table (default: a mirror of reflectance 1).
  // PREFIX.material_map = { PART = "NAME", ... }: the mesh file's parts to [materials.NAME].
  void parseMaterialMap(const ObjectEntry& e, ObjectDesc& o) {
    if (!e.materialMap) return;
    const TableReader obj(*e.table, e.prefix, file, entryKeys());
    const toml::table& t = obj.subtable(*e.materialMap, "material_map");
    const std::vector<std::string> keys = TableReader::keysOf(t);
    const TableReader mr(t, obj.name("material_map"), file, keys);
    if (keys.empty()) obj.fail(*e.materialMap, "material_map", "must map at least one mesh part to a [materials.NAME] table");
    for (const auto& k : keys) o.materialMap.push_back({k, namedMaterial(mr, *mr.get(k), k)});
    o.materialMapWhere = obj.where(*e.materialMap) + obj.name("material_map");
  }

  void parseMaterial(const TableReader& top) {
    parseNamedMaterials(top);
    static const toml::table kEmpty;
    const toml::node* mn = top.get("material");
    const ObjectEntry& te = m_entries[out.trackedIndex];
    if (!out.objectList && te.material && mn) {
      std::string other = whereOf(te.material->source(), file);
      other.resize(other.size() - 2);
      throw InputError(whereOf(sourceOf(*mn), file) + "[material] cannot be given together with object.material (" + other + ")");
    }
    // [material]: the material of every object that names none.
    const TableReader r(mn ? top.subtable(*mn, "material") : kEmpty, "material", file, materialKeys());
    bool defaultUsed = false;
    std::vector<std::string> again;  // the same table's warnings a second time
    auto materialOf = [&](const ObjectEntry& e, const Shape& shape) {
      if (e.material) return namedMaterial(TableReader(*e.table, e.prefix, file, entryKeys()), *e.material, "material");
      const bool first = !defaultUsed;
      defaultUsed = true;
      return detail::parseMaterial(r, MaterialDesc{}, objectRules(shape), first ? out.warnings : again);
    };
    parseMaterialMap(te, out.object);
    out.material = materialOf(te, out.object.shape);
    for (auto& f : out.fixedObjects) {
      parseMaterialMap(m_entries[f.index], f.object);
      f.material = materialOf(m_entries[f.index], f.object.shape);
    }
    if (mn && !defaultUsed) {
      detail::parseMaterial(r, MaterialDesc{}, objectRules(), again);
      out.warnings.push_back(whereOf(sourceOf(*mn), file) + "[material] is not used: every object names its material");
    }
  }

  // Named materials nobody uses are probably a typo in a name.
  void warnUnusedMaterials() {
    for (const auto& [k, v] : m_named)
      if (!m_used.count(k)) out.warnings.push_back(file + ": [materials." + k + "] is not used by the object or the board");
  }

  void parsePositions(const TableReader& top) {
    const toml::node* pn = top.get("positions");
    m_positionsWhere = pn ? whereOf(pn->source(), file) : m_objectWhere;
    m_positionsKey = pn ? "positions" : m_entries[out.trackedIndex].prefix + ".position";
    if (!pn) {
      if (!m_entries[out.trackedIndex].havePosition) {
        throw InputError(m_objectWhere + m_entries[out.trackedIndex].prefix + ".position is required when there is no [positions] table");
      }
      out.positions = PositionSet::fromList({out.object.position_m});
      return;
    }
    TableReader r(top.subtable(*pn, "positions"), "positions", file, {"list", "grid"});
    out.positions = positionSet(r);
  }

  // [gap] (the gap study's sweep) and [calibration] (the calibration sweep, and its sample
  // budget): the same list/grid keys as [positions]; absent means "use [positions]".
  void parseStudySweeps(const TableReader& top) {
    if (const toml::node* gn = top.get("gap")) {
      TableReader r(top.subtable(*gn, "gap"), "gap", file, {"list", "grid"});
      out.gapPositions = positionSet(r);
      checkAvoidSensors(*out.gapPositions, whereOf(gn->source(), file), "gap");
    }
    if (const toml::node* cn = top.get("calibration")) {
      TableReader r(top.subtable(*cn, "calibration"), "calibration", file, {"list", "grid", "samples"});
      if (auto n = r.get("samples")) {
        const std::int64_t v = r.integer(*n, "samples");
        if (v < 1) r.fail(*n, "samples", "must be >= 1 (got " + std::to_string(v) + ")");
        out.calibrationSamples = v;
      }
      if (r.has("list") || r.has("grid")) {
        out.calibrationPositions = positionSet(r);
        checkAvoidSensors(*out.calibrationPositions, whereOf(cn->source(), file), "calibration");
      }
    }
  }

  // A list or grid sweep from a table that holds "list" or "grid" (prefix names it in errors).
  PositionSet positionSet(const TableReader& r) {
    const std::string& pre = r.prefix();
    if (r.has("list") && r.has("grid")) r.fail(*r.get("grid"), "grid", "cannot be given together with " + pre + ".list");
    if (auto n = r.get("list")) {
      const toml::array* a = n->as_array();
      if (!a) r.fail(*n, "list", std::string("must be an array of [x, y, z] (got ") + typeName(*n) + ")");
      if (a->empty()) r.fail(*n, "list", "must not be empty");
      std::vector<Vec3> v;
      v.reserve(a->size());
      for (std::size_t i = 0; i < a->size(); ++i) v.push_back(lenVec(r, *a->get(i), "list[" + std::to_string(i) + "]"));
      return PositionSet::fromList(std::move(v));
    }
    if (auto g = r.get("grid")) {
      TableReader gr(r.subtable(*g, "grid"), pre + ".grid", file, {"min", "max", "steps"});
      const Vec3 mn = gr.vec3(gr.require("min"), "min");
      const toml::node& maxNode = gr.require("max");
      const Vec3 mx = gr.vec3(maxNode, "max");
      lenVec(gr, *gr.get("min"), "min");
      lenVec(gr, maxNode, "max");
      const toml::node& sn = gr.require("steps");
      const toml::array* sa = sn.as_array();
      if (!sa || sa->size() != 3) gr.fail(sn, "steps", "must be an array of 3 integers");
      std::array<std::int64_t, 3> steps{};
      for (std::size_t i = 0; i < 3; ++i) {
        const std::string key = "steps[" + std::to_string(i) + "]";
        steps[i] = gr.integer(*sa->get(i), key);
        if (steps[i] < 1) gr.fail(*sa->get(i), key, "must be >= 1: the grid is empty (got " + std::to_string(steps[i]) + ")");
      }
      for (int i = 0; i < 3; ++i) {
        if (mx[i] < mn[i]) {
          gr.fail(maxNode, "max", "must be >= " + pre + ".grid.min on every axis (axis " + std::to_string(i) + ": " +
                                      fmtNum(mx[i]) + " < " + fmtNum(mn[i]) + ")");
        }
      }
      const double total = static_cast<double>(steps[0]) * static_cast<double>(steps[1]) * static_cast<double>(steps[2]);
      if (total > 1e10) gr.fail(sn, "steps", "gives " + fmtNum(total) + " positions (at most 1e10)");
      return PositionSet::fromGrid(mn, mx, steps, units);
    }
    throw InputError(r.whereTable() + pre + " needs " + pre + ".list or " + pre + ".grid");
  }

  void parseSimulation(const TableReader& top) {
    static const toml::table kEmpty;
    const toml::node* sn = top.get("simulation");
    TableReader r(sn ? top.subtable(*sn, "simulation") : kEmpty, "simulation", file,
                  {"model", "gain", "samples", "max_bounces", "seed", "sampler", "estimator"});
    SimulationDesc& s = out.simulation;
    if (auto n = r.get("model")) {
      const std::string m = r.string(*n, "model");
      auto pm = parseSimulationModel(m);
      if (!pm) r.fail(*n, "model", "must be one of ideal-sum, ideal-product, raytrace (got \"" + m + "\")");
      s.model = *pm;
    }
    if (auto n = r.get("gain")) {
      s.gain = r.number(*n, "gain");
      r.positive(*n, "gain", s.gain);
      // P = g s^-2 with s within 1e-12 m and 2e6 m stays a finite, normal number.
      magnitude(r, *n, "gain", s.gain, 1e-200, 1e200, "W m^2");
      s.gainGiven = true;
    }
    if (auto n = r.get("samples")) {
      s.samples = r.integer(*n, "samples");
      if (s.samples < 1) r.fail(*n, "samples", "must be >= 1 (got " + std::to_string(s.samples) + ")");
    }
    if (auto n = r.get("max_bounces")) {
      s.maxBounces = r.integer(*n, "max_bounces");
      if (s.maxBounces < 0) r.fail(*n, "max_bounces", "must be >= 0 (got " + std::to_string(s.maxBounces) + ")");
    }
    if (auto n = r.get("sampler")) {
      const std::string m = r.string(*n, "sampler");
      if (m == "sobol") s.sampler = optics::SampleStream::Kind::Sobol;
      else if (m == "independent") s.sampler = optics::SampleStream::Kind::Independent;
      else r.fail(*n, "sampler", "must be sobol or independent (got \"" + m + "\")");
    }
    if (auto n = r.get("estimator")) {
      const std::string m = r.string(*n, "estimator");
      if (m == "bidirectional") s.bidirectional = true;
      else if (m != "emitter") r.fail(*n, "estimator", "must be emitter or bidirectional (got \"" + m + "\")");
      s.estimatorWhere = r.where(*n) + r.name("estimator");
    }
    if (auto n = r.get("seed")) {
      const std::int64_t seed = r.integer(*n, "seed");
      if (seed < 0) r.fail(*n, "seed", "must be >= 0 (got " + std::to_string(seed) + ")");
      s.seed = static_cast<std::uint64_t>(seed);
    }
  }

  std::vector<ObjectEntry> m_entries;                   // [object], or each [[objects]] entry
  std::map<std::string, MaterialDesc> m_named;          // [materials.NAME]
  std::set<std::string> m_used;                         // the names the object or board used

  // The keys of an [[objects]] entry: those of [object] and `tracked`.
  static const std::vector<const char*>& objectListKeys() {
    static const std::vector<const char*> k = [] {
      std::vector<const char*> v = objectKeys();
      v.push_back("tracked");
      return v;
    }();
    return k;
  }
  const std::vector<const char*>& entryKeys() const { return out.objectList ? objectListKeys() : objectKeys(); }
  static const std::vector<const char*>& objectKeys() {
    static const std::vector<const char*> k{"shape", "radius", "mesh", "mesh_units", "scale", "position", "rotation_deg", "anchor", "material", "pose", "material_map"};
    return k;
  }
  std::string m_objectWhere, m_positionsWhere, m_positionsKey;
};

// SceneDesc::physicsTables of the table the parser reads.
std::map<std::string, std::string> physicsTablesOf(const toml::table& root) {
  // [simulation]'s physics, the bounce limit, parseTable records as parsed.
  static const std::set<std::string> notPhysics{"positions", "gap", "calibration", "noise", "readout", "simulation"};
  std::map<std::string, std::string> out;
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (notPhysics.count(key)) continue;
    toml::table one;
    one.insert(key, v);
    std::ostringstream text;
    text << toml::toml_formatter(one);
    out[key] = text.str();
  }
  return out;
}

SceneDesc parseTable(toml::table& root, const std::string& path, const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) applyOverride(root, o);
  Parser p;
  p.file = path;
  KeyLedger ledger;
  {
    const KeyLedger::Scope scope(ledger);
    p.parse(root);
  }
  ledger.check();
  p.out.path = path;
  p.out.overrides = overrides;
  p.out.physicsTables = physicsTablesOf(root);
  // The bounce limit as parsed: a default written out is the same physics.
  p.out.physicsTables["simulation"] = "max_bounces = " + std::to_string(p.out.simulation.maxBounces) + "\n";
  return std::move(p.out);
}

}  // namespace

SceneDesc parseSceneString(const std::string& text, const std::string& path, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw InputError(whereOf(e.source(), path) + "syntax error: " + std::string(e.description()));
  }
  SceneDesc d = parseTable(root, path, overrides);
  d.source = text;
  return d;
}

SceneDesc parseSceneFile(const std::string& path, const std::vector<std::string>& overrides) {
  refuseFolderAsInput(path, "scene file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return parseSceneString(text.str(), path, overrides);
}

}  // namespace glint::scenes
