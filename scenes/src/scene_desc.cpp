#include "glint/scenes/scene_desc.h"
#include <algorithm>
#include <cstdio>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "glint/optics/error.h"

namespace glint::scenes {

std::size_t SceneDesc::pairCount() const {
  std::size_t c = 0;
  for (std::size_t e = 0; e < sensors.size(); ++e)
    for (std::size_t r = 0; r < sensors.size(); ++r) c += measured(e, r);
  return c;
}

bool SceneDesc::separateParts() const {
  for (const auto& s : sensors)
    if (s.part != SensorPart::Both) return true;
  return false;
}

double toMetres(double value, LengthUnit unit) {
  switch (unit) {
    case LengthUnit::Metre: return value;
    case LengthUnit::Centimetre: return value / 100.0;
    case LengthUnit::Millimetre: return value / 1000.0;
  }
  return value;
}

std::optional<LengthUnit> parseLengthUnit(const std::string& s) {
  if (s == "m") return LengthUnit::Metre;
  if (s == "cm") return LengthUnit::Centimetre;
  if (s == "mm") return LengthUnit::Millimetre;
  return std::nullopt;
}

std::string pointIn(const Vec3& p_m, LengthUnit unit) {
  const double u = toMetres(1.0, unit);
  char t[128];
  std::snprintf(t, sizeof t, "(%.6g, %.6g, %.6g) %s", p_m.x() / u, p_m.y() / u, p_m.z() / u, unitName(unit));
  return t;
}

const char* unitName(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::Metre: return "m";
    case LengthUnit::Centimetre: return "cm";
    case LengthUnit::Millimetre: return "mm";
  }
  return "?";
}

std::vector<std::pair<const char*, const PositionSet*>> SceneDesc::distinctSweeps() const {
  std::vector<std::pair<const char*, const PositionSet*>> out;
  const std::pair<const char*, const PositionSet*> all[] = {{"positions", &positions}, {"gap", &gapSweep()}, {"calibration", &calibrationSweep()}};
  for (const auto& s : all)
    if (std::none_of(out.begin(), out.end(), [&](const auto& o) { return o.second == s.second; })) out.push_back(s);
  return out;
}

const char* anchorName(Anchor a) {
  switch (a) {
    case Anchor::Centroid: return "centroid";
    case Anchor::Origin: return "origin";
    case Anchor::BBoxCenter: return "bbox-center";
  }
  return "?";
}

const char* materialName(MaterialModel m) {
  switch (m) {
    case MaterialModel::Lambert: return "lambert";
    case MaterialModel::Mirror: return "mirror";
    case MaterialModel::Phong: return "phong";
    case MaterialModel::Cone: return "cone";
    case MaterialModel::Measured: return "measured";
    case MaterialModel::Mixture: return "mixture";
  }
  return "?";
}

const char* simulationModelName(SimulationModel m) {
  switch (m) {
    case SimulationModel::IdealSum: return "ideal-sum";
    case SimulationModel::IdealProduct: return "ideal-product";
    case SimulationModel::Raytrace: return "raytrace";
  }
  return "?";
}

const char* samplerName(optics::SampleStream::Kind k) {
  return k == optics::SampleStream::Kind::Sobol ? "sobol" : "independent";
}

const char* estimatorName(bool bidirectional) { return bidirectional ? "bidirectional" : "emitter"; }

namespace {
bool reciprocalDiffuse(const MaterialDesc& m) {
  if (m.model == MaterialModel::Mixture)
    return std::all_of(m.components.begin(), m.components.end(), [](const MaterialDesc& c) { return reciprocalDiffuse(c); });
  return m.model == MaterialModel::Lambert || m.model == MaterialModel::Phong;
}
}  // namespace

std::string bidirectionalObstacle(const SceneDesc& d) {
  auto material = [](const MaterialDesc& m, const std::string& what) {
    return reciprocalDiffuse(m) ? std::string() : what + " is " + describe(m);
  };
  if (d.cover) return "the scene has a [cover] window";
  if (!d.fixedObjects.empty()) return "the scene has fixed [[objects]]";
  if (auto s = material(d.material, "the object's material"); !s.empty()) return s;
  for (const auto& [part, m] : d.object.materialMap)
    if (auto s = material(m, "material_map part \"" + part + "\""); !s.empty()) return s;
  if (d.board)
    if (auto s = material(d.board->material, "the board's material"); !s.empty()) return s;
  return "";
}

std::optional<SimulationModel> parseSimulationModel(const std::string& s) {
  if (s == "ideal-sum") return SimulationModel::IdealSum;
  if (s == "ideal-product") return SimulationModel::IdealProduct;
  if (s == "raytrace") return SimulationModel::Raytrace;
  return std::nullopt;
}

std::optional<optics::IdealModel> idealModelOf(SimulationModel m) {
  if (m == SimulationModel::IdealSum) return optics::IdealModel::Sum;
  if (m == SimulationModel::IdealProduct) return optics::IdealModel::Product;
  return std::nullopt;
}

std::string describe(const MaterialDesc& m) {
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::string(b);
  };
  std::string s = materialName(m.model);
  switch (m.model) {
    case MaterialModel::Lambert:
    case MaterialModel::Mirror: return s + " (reflectance " + num(m.reflectance) + ")";
    case MaterialModel::Phong: return s + " (reflectance " + num(m.reflectance) + ", exponent " + num(m.exponent) + ")";
    case MaterialModel::Cone:
      return s + " (reflectance " + num(m.reflectance) + ", half-angle " + num(m.halfAngle_deg) + " deg)";
    case MaterialModel::Measured:
      return s + " (" + (m.table ? m.table->format() : "?") + " \"" + m.filePath + "\", albedo " + num(m.reflectance) +
             " at normal incidence, up to " + num(m.table ? m.table->albedoMax() : 0.0) + ")";
    case MaterialModel::Mixture: {
      s += " of";
      for (std::size_t k = 0; k < m.components.size(); ++k)
        s += (k ? " + " : " ") + num(m.weights[k]) + " x " + describe(m.components[k]);
      return s;
    }
  }
  return s;
}

optics::Brdf MaterialDesc::brdf() const {
  switch (model) {
    case MaterialModel::Lambert: return optics::LambertBrdf{reflectance};
    case MaterialModel::Mirror: return optics::MirrorBrdf{reflectance};
    case MaterialModel::Phong: return optics::PhongBrdf{reflectance, exponent};
    case MaterialModel::Cone: return optics::ConeBrdf{reflectance, degToRad(halfAngle_deg)};
    case MaterialModel::Measured:
      GLINT_CHECK(table, "measured material without its table");
      return optics::MeasuredBrdf{table, table->albedoNormal()};
    case MaterialModel::Mixture: {
      GLINT_CHECK(components.size() == weights.size() && !components.empty(), "mixture of " << components.size());
      std::vector<optics::MixtureBrdf::Component> lobes;
      for (std::size_t k = 0; k < components.size(); ++k) {
        const optics::Brdf b = components[k].brdf();
        std::optional<optics::Lobe> lobe;
        std::visit(
            [&](const auto& m) {
              if constexpr (std::is_constructible_v<optics::Lobe, decltype(m)>) lobe = m;
            },
            b);
        GLINT_CHECK(lobe, "mixture component " << k << " is " << optics::toString(b));
        lobes.push_back({weights[k], *lobe});
      }
      return optics::MixtureBrdf::of(std::move(lobes));
    }
  }
  return optics::MirrorBrdf{reflectance};
}

std::array<Vec3, 4> BoardDesc::corners() const {
  const optics::Frame f(normal);
  const Vec3 c = center_m - depth_m * normal;
  const Vec3 u = f.toWorld(Vec3(0.5 * width_m, 0, 0)), v = f.toWorld(Vec3(0, 0.5 * height_m, 0));
  return {c - u - v, c + u - v, c + u + v, c - u + v};
}

Vec3 sensorPlaneNormal(const std::vector<SensorDesc>& sensors) {
  GLINT_CHECK(!sensors.empty(), "a scene without sensors");
  const Vec3 first = sensors.front().normal;
  Vec3 centroid = Vec3::Zero(), mean = Vec3::Zero();
  for (const auto& s : sensors) centroid += s.position_m, mean += s.normal;
  centroid /= double(sensors.size());
  double spread = 0, off = 0;
  for (const auto& s : sensors) {
    spread = std::max(spread, (s.position_m - centroid).norm());
    off = std::max(off, std::abs((s.position_m - centroid).dot(first)));
  }
  if (off <= 1e-9 * spread) return first;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& s : sensors) cov += (s.position_m - centroid) * (s.position_m - centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // eigenvalues ascending
  const Eigen::Vector3d lambda = eig.eigenvalues();
  if (!(lambda(1) > 1e-18 * lambda(2))) return mean.norm() > 1e-9 * double(sensors.size()) ? Vec3(mean.normalized()) : first;
  Vec3 n = eig.eigenvectors().col(0).normalized();
  const double side = n.dot(mean);
  if (std::abs(side) > 1e-9 * double(sensors.size())) {
    if (side < 0) n = -n;
  } else if (std::abs(n.z()) > 1e-12 ? n.z() < 0 : std::abs(n.x()) > 1e-12 ? n.x() < 0 : n.y() < 0) {
    n = -n;
  }
  return n;
}

PlaneRect sensorPlaneRect(const SceneDesc& scene) {
  PlaneRect g;
  if (scene.board) {
    const auto c = scene.board->corners();
    g.origin = c[0];
    g.width = (c[1] - c[0]).norm();
    g.height = (c[3] - c[0]).norm();
    g.u = (c[1] - c[0]) / g.width;
    g.v = (c[3] - c[0]) / g.height;
    g.normal = scene.board->normal;
    g.origin += scene.board->depth_m * g.normal;  // the sensors' plane
    return g;
  }
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const auto& s : scene.sensors) {
    lo = lo.cwiseMin(s.position_m);
    hi = hi.cwiseMax(s.position_m);
  }
  const Vec3 size = (hi - lo).cwiseMax(Vec3::Constant(0.02));
  const Vec3 centre = 0.5 * (lo + hi);
  g.normal = sensorPlaneNormal(scene.sensors);
  const optics::Frame f(g.normal);
  g.u = f.toWorld(Vec3(1, 0, 0));
  g.v = f.toWorld(Vec3(0, 1, 0));
  if (std::abs(g.normal.z()) > 0.999) {
    g.u = Vec3::UnitX();
    g.v = g.normal.cross(g.u).normalized();
  }
  g.width = 2 * std::max(std::abs(size.dot(g.u)), 0.02);
  g.height = 2 * std::max(std::abs(size.dot(g.v)), 0.02);
  g.origin = centre - 0.5 * g.width * g.u - 0.5 * g.height * g.v;
  return g;
}

PositionSet PositionSet::fromList(std::vector<Vec3> list) {
  PositionSet p;
  p.m_list = std::move(list);
  return p;
}

PositionSet PositionSet::fromGrid(const Vec3& min, const Vec3& max, const std::array<std::int64_t, 3>& steps,
                                  LengthUnit unit) {
  GLINT_CHECK(steps[0] >= 1 && steps[1] >= 1 && steps[2] >= 1, "grid steps");
  PositionSet p;
  p.m_isGrid = true;
  p.m_min = min;
  p.m_max = max;
  p.m_steps = steps;
  p.m_unit = unit;
  return p;
}

Vec3 PositionSet::gridMin_m() const { return Vec3(toMetres(m_min.x(), m_unit), toMetres(m_min.y(), m_unit), toMetres(m_min.z(), m_unit)); }
Vec3 PositionSet::gridMax_m() const { return Vec3(toMetres(m_max.x(), m_unit), toMetres(m_max.y(), m_unit), toMetres(m_max.z(), m_unit)); }

std::size_t PositionSet::size() const {
  if (!m_isGrid) return m_list.size();
  return static_cast<std::size_t>(m_steps[0] * m_steps[1] * m_steps[2]);
}

Vec3 PositionSet::at(std::size_t i) const {
  GLINT_CHECK(i < size(), "position " << i << " of " << size());
  if (!m_isGrid) return m_list[i];
  const auto nx = static_cast<std::size_t>(m_steps[0]), ny = static_cast<std::size_t>(m_steps[1]);
  const std::size_t idx[3] = {i % nx, (i / nx) % ny, i / (nx * ny)};
  Vec3 p;
  for (int a = 0; a < 3; ++a) {
    const auto n = m_steps[static_cast<std::size_t>(a)];
    // (min (n-1-k) + max k) / (n-1) in the file's unit, then to metres: exact for
    // integer-valued grids, and both ends are exact.
    const double k = static_cast<double>(idx[a]), d = static_cast<double>(n - 1);
    const double v = n > 1 ? (m_min[a] * (d - k) + m_max[a] * k) / d : m_min[a];
    p[a] = toMetres(v, m_unit);
  }
  return p;
}

}  // namespace glint::scenes
