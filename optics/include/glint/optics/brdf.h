#pragma once
// Reflection models: a closed set, std::variant of value types (../shared/STYLE.md,
// "Hot paths"). All directions are in the local frame (normal +z), unit, pointing away from
// the surface: wi towards the light, wo towards the viewer. A BRDF f has units 1/sr.
//
//   Lambert: f = rho / pi.                          Energy  = rho, reciprocal.
//   Mirror:  f = rho delta(wo - R(wi)), R(w) = (-x, -y, z). Energy = rho, reciprocal.
//   Phong:   the normalised ("modified") Phong lobe of Lafortune & Willems (1994):
//            f = rho (k + 2) / (2 pi) cos^k(alpha),  alpha = angle(wo, R(wi)), cos alpha > 0.
//            Energy = rho at normal incidence, < rho otherwise; reciprocal.
//   Cone:    the reflector of ../shared/papers/000, Section X.B, Fig. 13: the reflected light
//            spread uniformly (uniform radiant intensity, i.e. uniformly distributed ray
//            directions) over the cone of half-angle a around the mirror direction:
//            f cos(theta_o) = rho / Omega inside the cone, Omega = 2 pi (1 - cos a).
//            Energy = rho times the fraction of the cone above the horizon (= rho whenever
//            the whole cone is above it). Not reciprocal, by construction of "uniform
//            intensity" (f carries 1/cos(theta_o)).
//
//   Measured: a table read from a file (measured.h): MERL .binary or a CSV grid, interpolated
//            and importance-sampled by tabulated CDFs. Reciprocal when the table is.
//   Mixture: f = sum_c w_c f_c over non-delta lobes (Lambert, Phong, Cone, Measured), e.g.
//            diffuse + glossy skin. A lobe is sampled with probability proportional to
//            w_c rho_c (w_c when every rho_c is 0) and the sample weighed by the whole
//            mixture: weight = f cos(theta_o) / sum_c q_c pdf_c (one-sample MIS, Veach 1997
//            ch. 9), so the estimator is unbiased whatever the selection.
//
// sample(wi, u1, u2) draws wo with the density pdf(wi, wo) (solid angle) and returns
// weight = f cos(theta_o) / pdf; directions the lobe sends below the horizon are absorbed
// (std::nullopt). The mirror is a delta: its sample is exact, pdf() and eval() are 0.
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "glint/optics/measured.h"
#include "glint/optics/sampling.h"
#include "glint/optics/vec.h"

namespace glint::optics {

struct BrdfSample {
  Vec3 wo;
  double pdf;      // solid-angle density (0 for a delta lobe)
  double weight;   // f cos(theta_o) / pdf; rho for a delta lobe
  bool delta;
};

struct LambertBrdf {
  double reflectance = 0.5;
  double eval(const Vec3& wi, const Vec3& wo) const { return (wi.z() > 0.0 && wo.z() > 0.0) ? reflectance * kInvPi : 0.0; }
  double pdf(const Vec3& wi, const Vec3& wo) const { return (wi.z() > 0.0 && wo.z() > 0.0) ? wo.z() * kInvPi : 0.0; }
  std::optional<BrdfSample> sample(const Vec3& wi, double u1, double u2) const {
    if (wi.z() <= 0.0) return std::nullopt;
    const Vec3 wo = sampleCosineHemisphere(u1, u2);
    if (wo.z() <= 0.0) return std::nullopt;
    return BrdfSample{wo, wo.z() * kInvPi, reflectance, false};
  }
};

struct MirrorBrdf {
  double reflectance = 1.0;
  double eval(const Vec3&, const Vec3&) const { return 0.0; }
  double pdf(const Vec3&, const Vec3&) const { return 0.0; }
  std::optional<BrdfSample> sample(const Vec3& wi, double u1, double u2) const;
};

struct PhongBrdf {
  double reflectance = 0.9;
  double exponent = 50.0;  // k >= 0
  double eval(const Vec3& wi, const Vec3& wo) const;
  double pdf(const Vec3& wi, const Vec3& wo) const;
  std::optional<BrdfSample> sample(const Vec3& wi, double u1, double u2) const;
};

struct ConeBrdf {
  double reflectance = 0.9;
  double halfAngle_rad = 0.17453292519943295;  // a in (0, pi/2)
  double eval(const Vec3& wi, const Vec3& wo) const;
  double pdf(const Vec3& wi, const Vec3& wo) const;
  std::optional<BrdfSample> sample(const Vec3& wi, double u1, double u2) const;
};

struct MeasuredBrdf {
  std::shared_ptr<const MeasuredTable> table;
  double reflectance = 0.0;  // the table's albedo at normal incidence (for reports)
  double eval(const Vec3& wi, const Vec3& wo) const { return table->eval(wi, wo); }
  double pdf(const Vec3& wi, const Vec3& wo) const { return table->pdf(wi, wo); }
  std::optional<BrdfSample> sample(const Vec3& wi, double u1, double u2) const { return table->sample(wi, u1, u2); }
};

// The lobes a mixture can hold: the non-delta models.
using Lobe = std::variant<LambertBrdf, PhongBrdf, ConeBrdf, MeasuredBrdf>;

struct MixtureBrdf {
  struct Component {
    double weight = 1.0;  // > 0
    Lobe lobe;
  };
  std::vector<Component> components;
  std::vector<double> selectCdf;  // cumulative selection probabilities q_c (last = 1)
  double reflectance = 0.0;       // sum_c w_c rho_c
  // Components with their weights; InternalError when empty or a weight is not > 0.
  static MixtureBrdf of(std::vector<Component> components);
  double eval(const Vec3& wi, const Vec3& wo) const;
  double pdf(const Vec3& wi, const Vec3& wo) const;
  std::optional<BrdfSample> sample(const Vec3& wi, double u1, double u2) const;
};

using Brdf = std::variant<LambertBrdf, MirrorBrdf, PhongBrdf, ConeBrdf, MeasuredBrdf, MixtureBrdf>;

inline double eval(const Brdf& b, const Vec3& wi, const Vec3& wo) {
  return std::visit([&](const auto& m) { return m.eval(wi, wo); }, b);
}
inline double pdf(const Brdf& b, const Vec3& wi, const Vec3& wo) {
  return std::visit([&](const auto& m) { return m.pdf(wi, wo); }, b);
}
inline std::optional<BrdfSample> sample(const Brdf& b, const Vec3& wi, double u1, double u2) {
  return std::visit([&](const auto& m) { return m.sample(wi, u1, u2); }, b);
}
double reflectance(const Brdf& b);
inline bool isDelta(const Brdf& b) { return std::holds_alternative<MirrorBrdf>(b); }
std::string toString(const Brdf& b);

}  // namespace glint::optics
