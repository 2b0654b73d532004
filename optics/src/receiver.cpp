#include "glint/optics/receiver.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "glint/optics/error.h"
#include "glint/optics/sampling.h"
#include "glint/optics/vec.h"

namespace glint::optics {

ReceiverModel::ReceiverModel(double area_m2, double exponent, double cutoff_rad, double responsivity_A_W)
    : m_area(area_m2), m_exponent(exponent), m_cutoff(cutoff_rad), m_responsivity(responsivity_A_W) {
  GLINT_CHECK(area_m2 > 0.0 && exponent >= 0.0 && cutoff_rad > 0.0 && cutoff_rad <= kPi / 2 + 1e-12,
              toString());
  m_cosCutoff = std::max(0.0, std::cos(cutoff_rad));
}

ReceiverModel::ReceiverModel(double area_m2, std::shared_ptr<const AngularPattern> pattern, double cutoff_rad, double responsivity_A_W)
    : m_area(area_m2), m_exponent(0.0), m_cutoff(cutoff_rad), m_responsivity(responsivity_A_W), m_pattern(std::move(pattern)) {
  GLINT_CHECK(m_pattern && area_m2 > 0.0 && cutoff_rad > 0.0 && cutoff_rad <= kPi / 2 + 1e-12, toString());
  m_cosCutoff = std::max({0.0, std::cos(cutoff_rad), m_pattern->muLast()});
}

ReceiverModel::ReceiverModel(double area_m2, std::shared_ptr<const AngularPattern> pattern, std::shared_ptr<const AngularPattern> pattern90,
                             double cutoff_rad, double responsivity_A_W)
    : ReceiverModel(area_m2, std::move(pattern), cutoff_rad, responsivity_A_W) {
  GLINT_CHECK(pattern90, toString());
  m_pattern90 = std::move(pattern90);
  m_cosCutoff = std::max({0.0, std::cos(cutoff_rad), std::min(m_pattern->muLast(), m_pattern90->muLast())});
}

double ReceiverModel::responseLocal(const Vec3& d) const {
  if (!m_pattern90) return response(d.z());
  if (d.z() < m_cosCutoff || d.z() <= 0.0) return 0.0;
  const double c2 = cos2Azimuth(d.x(), d.y());
  return m_pattern->value(d.z()) * c2 + m_pattern90->value(d.z()) * (1.0 - c2);
}

double ReceiverModel::radius_m() const { return std::sqrt(m_area / kPi); }

std::string ReceiverModel::toString() const {
  std::ostringstream os;
  os << "Receiver{A=" << m_area << " m2, n=" << m_exponent << ", cutoff=" << radToDeg(m_cutoff)
     << " deg, responsivity=" << m_responsivity << " A/W}";
  return os.str();
}

EmitterModel responseAsSource(const ReceiverModel& r) {
  if (!r.pattern()) return EmitterModel(1.0, r.exponent(), r.cutoff_rad(), 0.0);
  auto copy = [](const AngularPattern* p) { return p ? std::make_shared<const AngularPattern>(*p) : nullptr; };
  return EmitterModel(1.0, copy(r.pattern()), r.cutoff_rad(), 0.0, copy(r.pattern90()));
}

}  // namespace glint::optics
