#include "glint/localizer/registry.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "glint/localizer/frame.h"
#include "glint/localizer/identifiability.h"
#include "glint/localizer/methods.h"

namespace glint::localizer {

bool Method::supports(ForwardModel m) const { return std::find(models.begin(), models.end(), m) != models.end(); }

namespace {

// Both forward models are linear in the gain (000 eqs. 1, 2: P = g f(p)), so readings, their
// standard errors, an absolute noise and a known gain scaled by one factor locate the same
// point with the gain scaled by it. Readings near the ends of the doubles (their largest beyond
// 2^+-kFar) are brought to O(1) by a power of two, which is exact, so that the methods'
// squares and products neither overflow nor underflow; other readings are left as they are.
constexpr int kFar = 256;

// The even power of two of the largest usable reading when that is beyond 2^+-kFar, else 0.
int farExponent(const Array& a, const Measurements& m) {
  double top = 0;
  for (std::size_t e = 0; e < a.size(); ++e)
    for (std::size_t r = 0; r < a.size(); ++r)
      if (m.usable(e, r)) top = std::max(top, m.power(Eigen::Index(e), Eigen::Index(r)));
  if (!(top > 0) || !std::isfinite(top)) return 0;
  const int k = std::ilogb(top);
  return std::abs(k) > kFar ? k & ~1 : 0;
}

// What a colocatedOnly method's refusal advises: the general methods, hanebeck only where it
// can run (a planar array, not collinear; an unknown gain needs readings of four or more
// emitters: hanebeck.cpp).
std::string generalMethods(const Array& a, const Measurements& m, const Options& o) {
  const PlaneFrame frame = PlaneFrame::of(a);
  if (!frame.planar) return "use ml (hanebeck needs a planar array)";
  if (frame.collinear) return "use ml (hanebeck needs sensors that are not collinear)";
  std::size_t emitting = 0;
  for (std::size_t e = 0; e < a.size(); ++e) {
    bool any = false;
    for (std::size_t r = 0; r < a.size() && !any; ++r) any = m.usable(e, r);
    emitting += any;
  }
  if (o.gain || emitting >= 4) return "use hanebeck or ml";
  return "use ml (hanebeck needs readings of four or more emitters with the gain unknown; " + std::to_string(emitting) +
         (emitting == 1 ? " has any)" : " have any)");
}

}  // namespace

Estimate Method::locate(const Array& a, const Measurements& m, const Options& o) const {
  if (!supports(o.model)) return Estimate::fail(Status::Unsupported, "the closed forms assume the sum model");
  if (colocatedOnly && !a.parts.empty()) {
    std::size_t single = 0;
    for (const Part p : a.parts) single += p != Part::Both;
    if (single > 0)
      return Estimate::fail(Status::Unsupported, name + " is derived for co-located emitters and receivers (000's sensor); " +
                                                     std::to_string(single) + " of this array's " + std::to_string(a.size()) +
                                                     " elements are a lone emitter or receiver: " + generalMethods(a, m, o));
  }
  if (colocatedOnly) {
    double apart = 0;
    for (std::size_t i = 0; i < a.size(); ++i) apart = std::max(apart, (a.emitters[i] - a.receivers[i]).norm());
    if (apart > 0 && apart > 1e-9 * a.diameter()) {  // the diameter (O(N^2)) only for an array that has offsets
      char buf[320];
      std::snprintf(buf, sizeof buf,
                    "%s is derived for co-located emitters and receivers (000's sensor); this array's are up to %.3g m apart: %s",
                    name.c_str(), apart, generalMethods(a, m, o).c_str());
      return Estimate::fail(Status::Unsupported, buf);
    }
  }
  if (const int k = farExponent(a, m); k != 0) {
    Measurements near = m;
    near.power = m.power.unaryExpr([k](double v) { return std::ldexp(v, -k); });
    near.stderr_ = m.stderr_.unaryExpr([k](double v) { return std::ldexp(v, -k); });
    Options on = o;
    if (on.gain) on.gain = std::ldexp(*on.gain, -k);
    if (on.noise) on.noise->abs = std::ldexp(on.noise->abs, -k);
    Estimate e = locate(a, near, on);
    if (e.status == Status::Ok) e.scale = std::ldexp(e.scale, k);  // residuals and covariances are not in power units
    return e;
  }
  Estimate e = run(a, m, o);
  // An estimate is a finite position with a finite, positive gain (readings near the edge of
  // the doubles can overflow the gain of a closed form that still finds a point).
  if (e.status == Status::Ok && (!e.position.allFinite() || !std::isfinite(e.scale) || !(e.scale > 0) || !std::isfinite(e.residual)))
    return Estimate::fail(Status::Failed, "non-finite estimate (position, gain or residual)");
  return idealModel ? checkIdentifiable(std::move(e), a, m, o) : e;
}

const std::vector<Method>& methods() {
  using M = ForwardModel;
  static const std::vector<Method> m = {
      {"spheroid", locateSpheroid, {M::Sum}, true, "000 Sections V-VIII, eqs. 9 and 14 (cross pairs)", true, true},
      {"sphere", locateSphere, {M::Sum}, true, "000 eqs. 13 and 15 (self pairs)", true, true},
      {"hanebeck", locateHanebeck, {M::Sum}, true, "001 eqs. 1-7, many emitters, planar array"},
      {"trilateration", locateTrilateration, {M::Sum}, true, "002 eqs. 0.5-0.11 (self pairs)", true, true},
      {"selig", locateSelig, {M::Sum}, true, "003 Section 2.4, pentaspherical form", true, true},
      {"ml", locateMaximumLikelihood, {M::Sum, M::Product}, false, "maximum likelihood on the powers (methods.h)"},
  };
  return m;
}

const Method* findMethod(std::string_view name) {
  for (const auto& m : methods())
    if (m.name == name) return &m;
  return nullptr;
}

std::string methodNames() {
  std::string s;
  for (const auto& m : methods()) s += (s.empty() ? "" : ", ") + m.name;
  return s;
}

std::vector<Estimate> locateBatch(const Method& method, const Array& a, const Eigen::MatrixXd& powers,
                                  const Eigen::MatrixXd* stderr_, const Options& o) {
  const auto n = Eigen::Index(a.size());
  std::vector<Estimate> out;
  out.reserve(std::size_t(powers.rows()));
  Measurements m(a.size());
  for (Eigen::Index i = 0; i < powers.rows(); ++i) {
    for (Eigen::Index e = 0; e < n; ++e)
      for (Eigen::Index r = 0; r < n; ++r) {
        m.power(e, r) = powers(i, e * n + r);
        if (stderr_) m.stderr_(e, r) = (*stderr_)(i, e * n + r);
      }
    out.push_back(method.locate(a, m, o));
  }
  return out;
}

}  // namespace glint::localizer
