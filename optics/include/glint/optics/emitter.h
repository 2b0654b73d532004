#pragma once
// LED emitter model (the "cos^m cone" of ../shared/papers/000, Section X.A, Fig. 11).
//
// Radiant intensity in the emitter's frame (axis +z):
//     I(theta) = I0 cos^m(theta)   for theta <= theta_c,   0 beyond the cutoff theta_c.
// Units: I0 in W/sr, theta in radians, radius in metres. theta_c is in (0, pi/2].
// A half-angle spec (I(theta_1/2) = I0/2) gives m = -ln 2 / ln cos(theta_1/2).
// Total flux: Phi = 2 pi I0 (1 - cos^(m+1) theta_c) / (m + 1).
// A datasheet pattern (pattern.h) replaces cos^m: I(theta) = I0 v(cos theta), the total flux
// 2 pi I0 times the pattern's integral over mu = cos(theta), directions sampled exactly in
// proportion to I (pdf = I / Phi).
// Two planes (pattern.h): I = I0 (v0(cos theta) cos^2 phi + v90(cos theta) sin^2 phi), phi the
// azimuth from the local x axis of the emitter's frame (optics::Frame of its normal; the
// world x axis for a +z normal); Phi = pi I0 (V0 + V90); directions drawn exactly in
// proportion to I. intensity(cosTheta) is then the azimuthal mean, intensityLocal the value.
// A non-zero radius makes the source a Lambertian-in-position disc: every point of the
// disc (uniform over its area) emits with the same normalised pattern, so the total
// intensity pattern is unchanged in the far field.
#include <memory>
#include <optional>
#include <string>

#include "glint/optics/pattern.h"
#include "glint/optics/sampling.h"

#include "glint/optics/vec.h"

namespace glint::optics {

struct EmitterDirectionSample {
  Vec3 direction;      // local frame, unit, z = cos(theta) >= cos(theta_c)
  double pdf;          // solid-angle density of `direction`
};

class EmitterModel {
public:
  EmitterModel() = default;
  EmitterModel(double intensity_W_sr, double exponent, double cutoff_rad, double radius_m);
  // A tabulated pattern instead of cos^m (exponent() is then 0 and pattern() is set).
  // With pattern90, pattern is the plane phi = 0 and pattern90 the plane phi = 90 deg.
  EmitterModel(double intensity_W_sr, std::shared_ptr<const AngularPattern> pattern, double cutoff_rad, double radius_m,
               std::shared_ptr<const AngularPattern> pattern90 = nullptr);

  // m = -ln 2 / ln cos(halfAngle): the exponent whose intensity halves at halfAngle.
  static double exponentFromHalfAngle(double halfAngle_rad);

  double intensity_W_sr() const { return m_intensity; }
  double exponent() const { return m_exponent; }
  double cutoff_rad() const { return m_cutoff; }
  double cosCutoff() const { return m_cosCutoff; }
  double radius_m() const { return m_radius; }
  const AngularPattern* pattern() const { return m_pattern.get(); }
  const AngularPattern* pattern90() const { return m_pattern90.get(); }  // null unless two planes
  bool asymmetric() const { return m_pattern90 != nullptr; }
  // I in W/sr towards a unit direction of the emitter's frame (axis +z).
  double intensityLocal(const Vec3& d) const;
  // pdf of sampleDirection for a unit direction of the emitter's frame: intensityLocal / Phi.
  double pdfDirectionLocal(const Vec3& d) const;

  // I(theta) in W/sr for a direction with cos(theta) = cosTheta to the axis.
  double intensity(double cosTheta) const {
    if (cosTheta < m_cosCutoff || cosTheta <= 0.0) return 0.0;
    if (m_pattern90) return m_intensity * 0.5 * (m_pattern->value(cosTheta) + m_pattern90->value(cosTheta));
    if (m_pattern) return m_intensity * m_pattern->value(cosTheta);
    return m_intensity * cosPower(cosTheta, m_exponent);
  }
  // Phi in W, closed form above.
  double totalFlux_W() const;
  // Fraction of the flux inside the cone cos(theta) >= cosLimit (clamped to the cutoff).
  double fluxFractionWithin(double cosLimit) const;

  // Direction distributed proportional to I(theta) inside the cutoff:
  // pdf(w) = (m+1) cos^m theta / (2 pi (1 - cos^(m+1) theta_c)).
  EmitterDirectionSample sampleDirection(double u1, double u2) const;
  double pdfDirection(double cosTheta) const;
  // Point on the emitting disc (local frame, z = 0), uniform over its area.
  Vec2 samplePoint(double u1, double u2) const;

  std::string toString() const;

private:
  double m_intensity = 1.0;
  double m_exponent = 1.0;
  double m_cutoff = kPi / 2;
  double m_cosCutoff = 0.0;
  double m_radius = 0.0;
  double m_norm = 0.0;  // 1 - cos^(m+1) theta_c; with a pattern, its integral over [cos theta_c, 1]
  std::shared_ptr<const AngularPattern> m_pattern;
  std::shared_ptr<const AngularPattern> m_pattern90;
  double m_plane0 = 1.0;  // two planes: V0 / (V0 + V90), the probability of drawing plane 0
};

}  // namespace glint::optics
