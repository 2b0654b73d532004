#include "glint/optics/brdf.h"

#include <cmath>
#include <sstream>

#include "glint/optics/error.h"
#include "glint/optics/sampling.h"

namespace glint::optics {

namespace {
// Build the frame of the lobe axis r and return the sampled direction in the surface frame.
Vec3 aroundAxis(const Vec3& axis, const Vec3& local) { return Frame(axis).toWorld(local); }
}  // namespace

// Mirror --------------------------------------------------------------------------------
std::optional<BrdfSample> MirrorBrdf::sample(const Vec3& wi, double, double) const {
  if (wi.z() <= 0.0) return std::nullopt;
  return BrdfSample{reflectLocal(wi), 0.0, reflectance, true};
}

// Phong ---------------------------------------------------------------------------------
double PhongBrdf::eval(const Vec3& wi, const Vec3& wo) const {
  if (wi.z() <= 0.0 || wo.z() <= 0.0) return 0.0;
  const double c = wo.dot(reflectLocal(wi));
  if (c <= 0.0) return 0.0;
  return reflectance * (exponent + 2.0) / (2.0 * kPi) * cosPower(c, exponent);
}
double PhongBrdf::pdf(const Vec3& wi, const Vec3& wo) const {
  if (wi.z() <= 0.0 || wo.z() <= 0.0) return 0.0;
  return powerCosinePdf(wo.dot(reflectLocal(wi)), exponent);
}
std::optional<BrdfSample> PhongBrdf::sample(const Vec3& wi, double u1, double u2) const {
  if (wi.z() <= 0.0) return std::nullopt;
  const Vec3 r = reflectLocal(wi);
  const Vec3 local = samplePowerCosine(u1, u2, exponent);
  const Vec3 wo = aroundAxis(r, local);
  if (wo.z() <= 0.0 || local.z() <= 0.0) return std::nullopt;
  const double p = powerCosinePdf(local.z(), exponent);
  // weight = f cos(theta_o) / pdf = rho (k+2)/(k+1) cos(theta_o)
  return BrdfSample{wo, p, reflectance * (exponent + 2.0) / (exponent + 1.0) * wo.z(), false};
}

// Cone (000 Fig. 13) --------------------------------------------------------------------
double ConeBrdf::eval(const Vec3& wi, const Vec3& wo) const {
  const double p = pdf(wi, wo);
  return p > 0.0 ? reflectance * p / wo.z() : 0.0;
}
double ConeBrdf::pdf(const Vec3& wi, const Vec3& wo) const {
  if (wi.z() <= 0.0 || wo.z() <= 0.0) return 0.0;
  const double cosMax = std::cos(halfAngle_rad);
  return wo.dot(reflectLocal(wi)) >= cosMax ? uniformConePdf(cosMax) : 0.0;
}
std::optional<BrdfSample> ConeBrdf::sample(const Vec3& wi, double u1, double u2) const {
  if (wi.z() <= 0.0) return std::nullopt;
  const double cosMax = std::cos(halfAngle_rad);
  const Vec3 wo = aroundAxis(reflectLocal(wi), sampleUniformCone(u1, u2, cosMax));
  if (wo.z() <= 0.0) return std::nullopt;
  return BrdfSample{wo, uniformConePdf(cosMax), reflectance, false};
}

// Mixture -------------------------------------------------------------------------------
MixtureBrdf MixtureBrdf::of(std::vector<Component> components) {
  GLINT_CHECK(!components.empty(), "a mixture needs at least one component");
  MixtureBrdf m;
  m.components = std::move(components);
  double total = 0.0, weights = 0.0;
  for (const auto& c : m.components) {
    GLINT_CHECK(c.weight > 0.0, "mixture weight " << c.weight);
    const double rho = std::visit([](const auto& l) { return l.reflectance; }, c.lobe);
    m.reflectance += c.weight * rho;
    total += c.weight * rho;
    weights += c.weight;
  }
  double acc = 0.0;
  for (const auto& c : m.components) {
    const double rho = std::visit([](const auto& l) { return l.reflectance; }, c.lobe);
    acc += total > 0.0 ? c.weight * rho / total : c.weight / weights;
    m.selectCdf.push_back(acc);
  }
  m.selectCdf.back() = 1.0;
  return m;
}
double MixtureBrdf::eval(const Vec3& wi, const Vec3& wo) const {
  double f = 0.0;
  for (const auto& c : components) f += c.weight * std::visit([&](const auto& l) { return l.eval(wi, wo); }, c.lobe);
  return f;
}
double MixtureBrdf::pdf(const Vec3& wi, const Vec3& wo) const {
  double p = 0.0, prev = 0.0;
  for (std::size_t k = 0; k < components.size(); ++k) {
    const double q = selectCdf[k] - prev;
    prev = selectCdf[k];
    if (q > 0.0) p += q * std::visit([&](const auto& l) { return l.pdf(wi, wo); }, components[k].lobe);
  }
  return p;
}
std::optional<BrdfSample> MixtureBrdf::sample(const Vec3& wi, double u1, double u2) const {
  if (wi.z() <= 0.0) return std::nullopt;
  std::size_t k = 0;
  while (k + 1 < components.size() && u1 >= selectCdf[k]) ++k;
  const double lo = k == 0 ? 0.0 : selectCdf[k - 1];
  const double v = std::min((u1 - lo) / (selectCdf[k] - lo), std::nextafter(1.0, 0.0));
  const auto s = std::visit([&](const auto& l) { return l.sample(wi, v, u2); }, components[k].lobe);
  if (!s) return std::nullopt;
  const double p = pdf(wi, s->wo);
  if (!(p > 0.0)) return std::nullopt;
  return BrdfSample{s->wo, p, eval(wi, s->wo) * s->wo.z() / p, false};
}

// Dispatch helpers ----------------------------------------------------------------------
double reflectance(const Brdf& b) {
  return std::visit([](const auto& m) { return m.reflectance; }, b);
}
std::string toString(const Brdf& b) {
  std::ostringstream os;
  std::visit(
      [&](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, LambertBrdf>) os << "Lambert{rho=" << m.reflectance << "}";
        if constexpr (std::is_same_v<T, MirrorBrdf>) os << "Mirror{rho=" << m.reflectance << "}";
        if constexpr (std::is_same_v<T, PhongBrdf>)
          os << "Phong{rho=" << m.reflectance << ", k=" << m.exponent << "}";
        if constexpr (std::is_same_v<T, ConeBrdf>)
          os << "Cone{rho=" << m.reflectance << ", half_angle=" << radToDeg(m.halfAngle_rad) << " deg}";
        if constexpr (std::is_same_v<T, MeasuredBrdf>)
          os << "Measured{" << m.table->format() << " " << m.table->path() << ", albedo(0)=" << m.reflectance << "}";
        if constexpr (std::is_same_v<T, MixtureBrdf>) {
          os << "Mixture{";
          for (std::size_t k = 0; k < m.components.size(); ++k) {
            os << (k ? " + " : "") << m.components[k].weight << " ";
            os << std::visit([](const auto& l) { return toString(Brdf(l)); }, m.components[k].lobe);
          }
          os << "}";
        }
      },
      b);
  return os.str();
}

}  // namespace glint::optics
