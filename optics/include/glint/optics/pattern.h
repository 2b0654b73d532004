#pragma once
// A datasheet angular pattern: an LED's relative radiant intensity or a photodiode's relative
// sensitivity as a table of (angle from the axis in degrees, value), rotationally symmetric
// (or one table per plane of a two-plane datasheet, below).
//
// The table starts at 0 deg with a positive value, angles strictly increase up to at most
// 90 deg, values are finite and >= 0. It is normalised to its value at 0 deg (the scene's
// I0 or responsivity scales it) and is 0 beyond its last angle. Between two nodes, with
// mu = cos(theta), the pattern is the power law through both,
//     v(mu) = v_k (mu / mu_k)^p_k,   p_k = ln(v_k+1 / v_k) / ln(mu_k+1 / mu_k),
// which is monotone between the nodes and exact for a table of cos^m (every p_k = m); an
// interval that ends at a zero value or at mu = 0 is linear in mu instead.
//
// Sampling (for emitters): mu with density proportional to v(mu) over [muMin, 1] (the solid
// angle element is dmu dphi): an interval by the tabulated CDF of the intervals' integrals,
// then mu inside it by inverting the interval's integral in closed form.
#include <string>
#include <utility>
#include <vector>

namespace glint::optics {

// Two planes (an asymmetric part's datasheet: one curve in the plane phi = 0, one in the plane
// phi = 90 deg, phi the azimuth about the axis from the part's local x axis):
//     v(mu, phi) = v0(mu) cos^2 phi + v90(mu) sin^2 phi,
// the elliptical interpolation between the planes, exact in both. Its integral over the
// hemisphere is pi (V0 + V90), V the planes' integrals over mu: an emitter draws plane 0 with
// probability V0 / (V0 + V90), then mu from that plane's pattern and phi with density
// cos^2 phi / pi (plane 0) or sin^2 phi / pi (plane 90): exactly v / (pi (V0 + V90)).

// cos^2 phi of a local direction (x, y, z): 1/2 on the axis, where both planes agree.
double cos2Azimuth(double x, double y);
// phi in [0, 2 pi) with density cos^2(phi) / pi (or sin^2(phi) / pi when `sine`), from one
// uniform number u in [0, 1): the inverse of F(phi) = (2 phi + sin 2 phi) / (4 pi) by bisection.
double sampleAzimuthCos2(double u, bool sine);

class AngularPattern {
public:
  // InputError (naming `where`) for a table that breaks the rules above.
  static AngularPattern fromTable(const std::vector<std::pair<double, double>>& degValue, const std::string& where);
  // A table of cos^m at `steps` + 1 equal angle steps from 0 to `lastDeg` (for tests and the
  // shipped examples).
  static AngularPattern cosinePower(double m, int steps, double lastDeg);

  // v(mu), 1 at mu = 1, 0 for mu < muLast() (and for mu <= 0).
  double value(double mu) const;
  // The integral of v over mu in [muLo, 1].
  double integral(double muLo) const;
  // mu in [muLo, 1] with density v(mu) / integral(muLo), from one uniform number u in [0, 1).
  double sampleMu(double u, double muLo) const;
  // The same pattern with its CDF over [muLo, 1] tabulated: sampleMu(u, muLo) then costs a
  // binary search and one inversion (the emitters keep theirs at their cutoff).
  AngularPattern preparedFor(double muLo) const;
  double muLast() const { return m_mu.back(); }
  const std::vector<std::pair<double, double>>& table() const { return m_table; }
  // The normalised table at full precision: what an output depends on.
  std::string fingerprint() const;

private:
  struct Interval {
    double lo, hi;    // mu range, lo < hi (lo = cos of the larger angle)
    double vLo, vHi;  // values at lo and hi
    bool power;       // v = vHi (mu / hi)^p, else linear in mu
    double p;
  };
  double valueIn(const Interval& s, double mu) const;
  double integralIn(const Interval& s, double lo, double hi) const;  // over [lo, hi] within s
  double invertIn(const Interval& s, double lo, double target) const;  // mu with integral(lo, mu) = target

  std::vector<std::pair<double, double>> m_table;  // degrees, normalised values
  std::vector<double> m_mu;                        // cos of the angles, decreasing
  std::vector<Interval> m_iv;                      // m_iv[k] between m_mu[k + 1] and m_mu[k]
  double m_preparedLo = -1;                        // preparedFor's muLo (-1: none)
  std::vector<double> m_cum;                       // integral from mu = 1 down to the end of m_iv[k], clipped
};

}  // namespace glint::optics
