#include "glint/optics/emitter.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "glint/optics/error.h"
#include "glint/optics/sampling.h"

namespace glint {

std::string toString(const Vec3& v) {
  std::ostringstream os;
  os.precision(17);
  os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

namespace optics {

EmitterModel::EmitterModel(double intensity_W_sr, double exponent, double cutoff_rad, double radius_m)
    : m_intensity(intensity_W_sr), m_exponent(exponent), m_cutoff(cutoff_rad), m_radius(radius_m) {
  GLINT_CHECK(exponent >= 0.0 && cutoff_rad > 0.0 && cutoff_rad <= kPi / 2 + 1e-12 && radius_m >= 0.0,
              toString());
  m_cosCutoff = std::max(0.0, std::cos(cutoff_rad));
  m_norm = 1.0 - std::pow(m_cosCutoff, m_exponent + 1.0);
}

EmitterModel::EmitterModel(double intensity_W_sr, std::shared_ptr<const AngularPattern> pattern, double cutoff_rad, double radius_m,
                           std::shared_ptr<const AngularPattern> pattern90)
    : m_intensity(intensity_W_sr), m_exponent(0.0), m_cutoff(cutoff_rad), m_radius(radius_m) {
  GLINT_CHECK(pattern && cutoff_rad > 0.0 && cutoff_rad <= kPi / 2 + 1e-12 && radius_m >= 0.0, toString());
  const double last = pattern90 ? std::min(pattern->muLast(), pattern90->muLast()) : pattern->muLast();
  m_cosCutoff = std::max({0.0, std::cos(cutoff_rad), last});
  m_pattern = std::make_shared<const AngularPattern>(pattern->preparedFor(m_cosCutoff));
  m_norm = m_pattern->integral(m_cosCutoff);
  if (pattern90) {
    m_pattern90 = std::make_shared<const AngularPattern>(pattern90->preparedFor(m_cosCutoff));
    const double v90 = m_pattern90->integral(m_cosCutoff);
    m_plane0 = m_norm / (m_norm + v90);
    m_norm = 0.5 * (m_norm + v90);  // Phi = 2 pi I0 m_norm = pi I0 (V0 + V90)
  }
  GLINT_CHECK(m_norm > 0.0, "a pattern with no intensity inside the cutoff: " << toString());
}

double EmitterModel::exponentFromHalfAngle(double halfAngle_rad) {
  // ln cos t = ln(1 - 2 sin^2(t/2)), without the cancellation of 1 - cos t: log(cos t) is 0
  // below t ~ 1e-8 rad (m = -inf) and loses digits below a degree.
  const double s = std::sin(0.5 * halfAngle_rad);
  return -std::log(2.0) / std::log1p(-2.0 * s * s);
}

double EmitterModel::totalFlux_W() const {
  if (m_pattern) return 2.0 * kPi * m_intensity * m_norm;
  return 2.0 * kPi * m_intensity * m_norm / (m_exponent + 1.0);
}

double EmitterModel::fluxFractionWithin(double cosLimit) const {
  const double c = std::max(cosLimit, m_cosCutoff);
  if (c >= 1.0) return 0.0;
  if (m_pattern90) return 0.5 * (m_pattern->integral(c) + m_pattern90->integral(c)) / m_norm;
  if (m_pattern) return m_pattern->integral(c) / m_norm;
  return (1.0 - std::pow(c, m_exponent + 1.0)) / m_norm;
}

double EmitterModel::intensityLocal(const Vec3& d) const {
  if (!m_pattern90) return intensity(d.z());
  if (d.z() < m_cosCutoff || d.z() <= 0.0) return 0.0;
  const double c2 = cos2Azimuth(d.x(), d.y());
  return m_intensity * (m_pattern->value(d.z()) * c2 + m_pattern90->value(d.z()) * (1.0 - c2));
}

double EmitterModel::pdfDirectionLocal(const Vec3& d) const {
  if (!m_pattern90) return pdfDirection(d.z());
  return intensityLocal(d) / totalFlux_W();
}

EmitterDirectionSample EmitterModel::sampleDirection(double u1, double u2) const {
  if (m_pattern90) {
    // Plane 0 with probability m_plane0 (u1 rescaled to stay uniform), then mu and phi.
    const bool plane0 = u1 < m_plane0;
    const double u = plane0 ? u1 / m_plane0 : (u1 - m_plane0) / (1.0 - m_plane0);
    const double mu = (plane0 ? m_pattern : m_pattern90)->sampleMu(std::min(u, std::nextafter(1.0, 0.0)), m_cosCutoff);
    const Vec3 d = sphericalDirection(mu, sampleAzimuthCos2(u2, !plane0));
    return {d, pdfDirectionLocal(d)};
  }
  // Invert the CDF of cos(theta): F(c) = (1 - c^(m+1)) / (1 - cos^(m+1) theta_c), or the
  // pattern's tabulated CDF; the (m + 1)-th root is a square root for the common m = 1.
  const double x = 1.0 - u1 * m_norm;
  const double cosTheta = m_pattern           ? m_pattern->sampleMu(u1, m_cosCutoff)
                          : m_exponent == 1.0 ? std::sqrt(x)
                                              : std::pow(x, 1.0 / (m_exponent + 1.0));
  const Vec3 d = sphericalDirectionTurns(cosTheta, u2);
  return {d, pdfDirection(d.z())};
}

double EmitterModel::pdfDirection(double cosTheta) const {
  if (cosTheta < m_cosCutoff || cosTheta <= 0.0) return 0.0;
  if (m_pattern) return intensity(cosTheta) / m_intensity / (2.0 * kPi * m_norm);  // two planes: the azimuthal mean
  return (m_exponent + 1.0) * cosPower(cosTheta, m_exponent) / (2.0 * kPi * m_norm);
}

Vec2 EmitterModel::samplePoint(double u1, double u2) const {
  return m_radius * sampleUniformDiscConcentric(u1, u2);
}

std::string EmitterModel::toString() const {
  std::ostringstream os;
  os << "Emitter{I0=" << m_intensity << " W/sr, " << (m_pattern ? "pattern of " + std::to_string(m_pattern->table().size()) + " rows" + (m_pattern90 ? " (two planes)" : "") : "m=" + std::to_string(m_exponent)) << ", cutoff=" << radToDeg(m_cutoff)
     << " deg, radius=" << m_radius << " m}";
  return os.str();
}

}  // namespace optics
}  // namespace glint
