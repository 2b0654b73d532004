#pragma once
// Photodiode receiver model.
//
// A receiver of aperture area A (m^2) with axis +z in its frame reports, for a beam of
// irradiance E_normal (W/m^2, measured on a plane normal to the beam) arriving at angle phi
// to its axis,
//     P = responsivity * A * E_normal * cos^n(phi)    for phi <= phi_c,   0 beyond.
// n = 1 is a flat photodiode (projected area); responsivity is in A/W, and 1 reports the
// optical power in W. phi_c is in (0, pi/2].
#include <memory>
#include <string>

#include "glint/optics/emitter.h"
#include "glint/optics/pattern.h"
#include "glint/optics/sampling.h"
#include "glint/optics/vec.h"

namespace glint::optics {

class ReceiverModel {
public:
  ReceiverModel() = default;
  ReceiverModel(double area_m2, double exponent, double cutoff_rad, double responsivity_A_W);
  // A datasheet sensitivity (pattern.h) instead of cos^n: response = v(cos phi).
  ReceiverModel(double area_m2, std::shared_ptr<const AngularPattern> pattern, double cutoff_rad, double responsivity_A_W);
  // Two planes (pattern.h): response = v0(cos phi) cos^2 a + v90(cos phi) sin^2 a, a the azimuth
  // of the arriving light about the axis from the local x axis of the receiver's frame
  // (optics::Frame of its normal; the world x axis for a +z normal).
  ReceiverModel(double area_m2, std::shared_ptr<const AngularPattern> pattern, std::shared_ptr<const AngularPattern> pattern90,
                double cutoff_rad, double responsivity_A_W);

  double area_m2() const { return m_area; }
  double exponent() const { return m_exponent; }
  double cutoff_rad() const { return m_cutoff; }
  double cosCutoff() const { return m_cosCutoff; }
  double responsivity_A_W() const { return m_responsivity; }
  const AngularPattern* pattern() const { return m_pattern.get(); }
  const AngularPattern* pattern90() const { return m_pattern90.get(); }  // null unless two planes
  bool asymmetric() const { return m_pattern90 != nullptr; }
  // The response to light arriving from the unit direction d of the receiver's frame (towards
  // the source; axis +z). response(cosPhi) is its azimuthal mean for two planes.
  double responseLocal(const Vec3& d) const;
  // Radius of the disc of area A.
  double radius_m() const;

  // Angular response cos^n(phi) (0 beyond the cutoff), dimensionless.
  double response(double cosPhi) const {
    if (cosPhi < m_cosCutoff || cosPhi <= 0.0) return 0.0;
    if (m_pattern90) return 0.5 * (m_pattern->value(cosPhi) + m_pattern90->value(cosPhi));
    if (m_pattern) return m_pattern->value(cosPhi);
    return cosPower(cosPhi, m_exponent);
  }
  // Reported power for a beam of normal irradiance E at cos(phi) = cosPhi.
  double power(double irradianceNormal_W_m2, double cosPhi) const {
    return m_responsivity * m_area * irradianceNormal_W_m2 * response(cosPhi);
  }

  std::string toString() const;

private:
  double m_area = 1e-6;
  double m_exponent = 1.0;
  double m_cutoff = 1.5707963267948966;
  double m_cosCutoff = 0.0;
  double m_responsivity = 1.0;
  std::shared_ptr<const AngularPattern> m_pattern;
  std::shared_ptr<const AngularPattern> m_pattern90;
};

// The response as a source of unit on-axis intensity: intensityLocal(d) = responseLocal(d) for
// every direction d of the frame (cos^n, a pattern or two planes, with the cutoff), so its
// sampleDirection draws directions in proportion to the response (pdf = response / its
// integral over the hemisphere): the receiver side of the bidirectional estimator.
EmitterModel responseAsSource(const ReceiverModel& r);

}  // namespace glint::optics
