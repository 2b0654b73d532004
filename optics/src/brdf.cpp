#include "glint/optics/brdf.h"

#include <cmath>
#include <sstream>

#include "glint/optics/sampling.h"

namespace glint::optics {

namespace {
// Build the frame of the lobe axis r and return the sampled direction in the surface frame.
Vec3 aroundAxis(const Vec3& axis, const Vec3& local) { return Frame(axis).toWorld(local); }
}  // namespace

// Lambert -------------------------------------------------------------------------------
double LambertBrdf::eval(const Vec3& wi, const Vec3& wo) const {
  return (wi.z() > 0.0 && wo.z() > 0.0) ? reflectance * kInvPi : 0.0;
}
double LambertBrdf::pdf(const Vec3& wi, const Vec3& wo) const {
  return (wi.z() > 0.0 && wo.z() > 0.0) ? wo.z() * kInvPi : 0.0;
}
std::optional<BrdfSample> LambertBrdf::sample(const Vec3& wi, double u1, double u2) const {
  if (wi.z() <= 0.0) return std::nullopt;
  const Vec3 wo = sampleCosineHemisphere(u1, u2);
  if (wo.z() <= 0.0) return std::nullopt;
  return BrdfSample{wo, wo.z() * kInvPi, reflectance, false};
}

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

// Dispatch helpers ----------------------------------------------------------------------
double reflectance(const Brdf& b) {
  return std::visit([](const auto& m) { return m.reflectance; }, b);
}
bool isDelta(const Brdf& b) { return std::holds_alternative<MirrorBrdf>(b); }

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
      },
      b);
  return os.str();
}

}  // namespace glint::optics
