#include "glint/optics/pattern.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "glint/optics/error.h"
#include "glint/optics/vec.h"

namespace glint::optics {

namespace {
std::string g(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

AngularPattern AngularPattern::fromTable(const std::vector<std::pair<double, double>>& t, const std::string& where) {
  if (t.size() < 2) throw InputError(where + ": a pattern needs at least two (angle, value) rows");
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto [a, v] = t[i];
    const std::string row = where + ": row " + std::to_string(i + 1) + " (" + g(a) + " deg, " + g(v) + ")";
    if (!std::isfinite(a) || !std::isfinite(v)) throw InputError(row + ": angle and value must be finite numbers");
    if (i == 0 && a != 0.0) throw InputError(row + ": the first angle must be 0 deg (the axis)");
    if (i > 0 && !(a > t[i - 1].first)) throw InputError(row + ": angles must increase strictly");
    if (a > 90.0) throw InputError(row + ": angles must be at most 90 deg");
    if (v < 0.0) throw InputError(row + ": values must be >= 0");
    if (i == 0 && !(v > 0.0)) throw InputError(row + ": the value on the axis must be > 0");
    // The pattern lives in cos(angle): two angles must have different cosines in doubles.
    if (i > 0 && !(std::cos(a * kPi / 180.0) < std::cos(t[i - 1].first * kPi / 180.0)))
      throw InputError(row + ": too close to the previous angle (the same cos(angle) in double precision)");
    if (!std::isfinite(v / t.front().second)) throw InputError(row + ": the value relative to the axis's is beyond the doubles");
  }
  AngularPattern p;
  const double v0 = t.front().second;
  for (const auto& [a, v] : t) {
    p.m_table.push_back({a, v / v0});
    p.m_mu.push_back(a == 90.0 ? 0.0 : std::cos(a * kPi / 180.0));
  }
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    Interval s{p.m_mu[k + 1], p.m_mu[k], p.m_table[k + 1].second, p.m_table[k].second, false, 0.0};
    if (s.lo > 0 && s.vLo > 0 && s.vHi > 0) {
      s.power = true;
      s.p = std::log(s.vLo / s.vHi) / std::log(s.lo / s.hi);
    }
    p.m_iv.push_back(s);
  }
  return p;
}

AngularPattern AngularPattern::cosinePower(double m, int steps, double lastDeg) {
  std::vector<std::pair<double, double>> t;
  for (int i = 0; i <= steps; ++i) {
    const double a = lastDeg * i / steps;
    t.push_back({a, a == 90.0 ? 0.0 : std::pow(std::cos(a * kPi / 180.0), m)});
  }
  return fromTable(t, "cos^m pattern");
}

double AngularPattern::valueIn(const Interval& s, double mu) const {
  if (s.power) return s.vHi * std::pow(mu / s.hi, s.p);
  return s.vLo + (s.vHi - s.vLo) * (mu - s.lo) / (s.hi - s.lo);
}

double AngularPattern::value(double mu) const {
  if (mu >= 1.0) return 1.0;
  if (!(mu >= m_mu.back()) || mu <= 0.0) return 0.0;
  // m_mu decreases: the first node at or below mu ends the interval.
  const auto it = std::lower_bound(m_mu.begin(), m_mu.end(), mu, [](double a, double b) { return a > b; });
  const std::size_t k = it == m_mu.begin() ? 0 : std::size_t(it - m_mu.begin()) - 1;
  return valueIn(m_iv[std::min(k, m_iv.size() - 1)], mu);
}

double AngularPattern::integralIn(const Interval& s, double lo, double hi) const {
  if (!(hi > lo)) return 0.0;
  if (s.power) {
    const double q = s.p + 1.0;
    if (std::abs(q) < 1e-12) return s.vHi * s.hi * std::log(hi / lo);
    const double c = s.vHi / std::pow(s.hi, s.p);
    return c * (std::pow(hi, q) - std::pow(lo, q)) / q;
  }
  const double b = (s.vHi - s.vLo) / (s.hi - s.lo);
  const double x0 = lo - s.lo, x1 = hi - s.lo;
  return s.vLo * (x1 - x0) + 0.5 * b * (x1 * x1 - x0 * x0);
}

double AngularPattern::integral(double muLo) const {
  double sum = 0;
  for (const auto& s : m_iv) sum += integralIn(s, std::max(s.lo, muLo), s.hi);
  return sum;
}

double AngularPattern::invertIn(const Interval& s, double lo, double t) const {
  double mu;
  if (s.power) {
    const double q = s.p + 1.0;
    if (std::abs(q) < 1e-12) {
      mu = lo * std::exp(t / (s.vHi * s.hi));
    } else {
      const double c = s.vHi / std::pow(s.hi, s.p);
      mu = std::pow(std::pow(lo, q) + t * q / c, 1.0 / q);
    }
  } else {
    const double b = (s.vHi - s.vLo) / (s.hi - s.lo), xl = lo - s.lo;
    const double c = t + s.vLo * xl + 0.5 * b * xl * xl;  // the integral from s.lo
    const double disc = std::max(0.0, s.vLo * s.vLo + 2.0 * b * c);
    const double x = c > 0 ? 2.0 * c / (s.vLo + std::sqrt(disc)) : 0.0;
    mu = s.lo + x;
  }
  return std::clamp(mu, lo, s.hi);
}

AngularPattern AngularPattern::preparedFor(double muLo) const {
  AngularPattern p = *this;
  p.m_preparedLo = muLo;
  p.m_cum.clear();
  double cum = 0;
  for (const auto& s : m_iv) p.m_cum.push_back(cum += integralIn(s, std::max(s.lo, muLo), s.hi));
  return p;
}

double AngularPattern::sampleMu(double u, double muLo) const {
  if (muLo == m_preparedLo && !m_cum.empty() && m_cum.back() > 0) {
    const double target = u * m_cum.back();
    std::size_t k = std::size_t(std::upper_bound(m_cum.begin(), m_cum.end(), target) - m_cum.begin());
    k = std::min(k, m_cum.size() - 1);
    while (k > 0 && !(m_cum[k] > m_cum[k - 1])) --k;  // u -> 1: back to the last interval with weight
    const Interval& s = m_iv[k];
    const double before = k ? m_cum[k - 1] : 0.0, w = m_cum[k] - before;
    return invertIn(s, std::max(s.lo, muLo), w - (target - before));
  }
  const double target = u * integral(muLo);
  double cum = 0;
  // From the axis outwards; the last interval with weight takes what rounding leaves.
  const Interval* last = nullptr;
  double lastLo = 0;
  for (const auto& s : m_iv) {
    const double lo = std::max(s.lo, muLo);
    const double w = integralIn(s, lo, s.hi);
    if (!(w > 0)) continue;
    last = &s, lastLo = lo;
    if (cum + w > target) return invertIn(s, lo, w - (target - cum));
    cum += w;
  }
  GLINT_CHECK(last != nullptr, "a pattern with no weight above mu " << muLo);
  return lastLo;
}

std::string AngularPattern::fingerprint() const {
  std::string s = "pattern";
  char b[64];
  for (const auto& [a, v] : m_table) {
    std::snprintf(b, sizeof b, " %.17g:%.17g", a, v);
    s += b;
  }
  return s;
}

double cos2Azimuth(double x, double y) {
  const double r2 = x * x + y * y;
  return r2 > 0 ? x * x / r2 : 0.5;
}

double sampleAzimuthCos2(double u, bool sine) {
  // psi = 2 phi: psi + sin(psi) = 4 pi u, monotone; solved on the period [0, 2 pi) that holds it.
  const double t = 4.0 * kPi * std::clamp(u, 0.0, 1.0);
  const double period = std::floor(t / (2.0 * kPi));
  const double tp = t - 2.0 * kPi * period;
  double lo = 0.0, hi = 2.0 * kPi;
  for (int i = 0; i < 64 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mid + std::sin(mid) < tp ? lo : hi) = mid;
  }
  const double phi = 0.5 * (0.5 * (lo + hi) + 2.0 * kPi * period) + (sine ? 0.5 * kPi : 0.0);
  return std::fmod(phi, 2.0 * kPi);
}

}  // namespace glint::optics
