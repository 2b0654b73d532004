#include "glint/optics/receiver.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "glint/optics/error.h"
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

double ReceiverModel::radius_m() const { return std::sqrt(m_area / kPi); }

double ReceiverModel::response(double cosPhi) const {
  if (cosPhi < m_cosCutoff || cosPhi <= 0.0) return 0.0;
  if (m_pattern) return m_pattern->value(cosPhi);
  return std::pow(cosPhi, m_exponent);
}

std::string ReceiverModel::toString() const {
  std::ostringstream os;
  os << "Receiver{A=" << m_area << " m2, n=" << m_exponent << ", cutoff=" << radToDeg(m_cutoff)
     << " deg, responsivity=" << m_responsivity << " A/W}";
  return os.str();
}

}  // namespace glint::optics
