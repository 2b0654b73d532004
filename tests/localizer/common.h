#pragma once
#include "glint/localizer/methods.h"
#include "glint/localizer/registry.h"
#include "glint/optics/ideal.h"
#include "glint/optics/rng.h"
#include "test_util.h"

namespace glint::test {

inline localizer::Array colocated(const std::vector<Vec3>& pts) {
  localizer::Array a;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    a.names.push_back(std::string("S").append(std::to_string(i)));
    a.emitters.push_back(pts[i]);
    a.receivers.push_back(pts[i]);
  }
  return a;
}

inline localizer::Measurements idealMeasurements(const localizer::Array& a, const Vec3& p, double gain,
                                                 localizer::ForwardModel model = localizer::ForwardModel::Sum) {
  localizer::Measurements m(a.size());
  for (std::size_t e = 0; e < a.size(); ++e)
    for (std::size_t r = 0; r < a.size(); ++r)
      m.power(Eigen::Index(e), Eigen::Index(r)) = optics::idealPower(model, p, a.emitters[e], a.receivers[r], gain);
  m.truth = p;
  return m;
}

// 000's worked example, in cm.
inline localizer::Array mouse4() { return colocated({{3, 2, 0}, {9, 5, 0}, {6, 10, 0}, {2, 9, 0}}); }

}  // namespace glint::test
