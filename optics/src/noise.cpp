#include "glint/optics/noise.h"

#include <algorithm>
#include <cmath>

#include "glint/optics/vec.h"

namespace glint::optics {

double sampleStandardNormal(Rng& rng) {
  const double u1 = 1.0 - rng.uniform();  // (0, 1]
  const double u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

namespace {

// ln(k!) - [(k + 1/2) ln k - k + ln(2 pi) / 2], the error of Stirling's formula (Loader 2000):
// its asymptotic series above 15, the difference itself (no cancellation there) below.
double stirlerr(double k) {
  constexpr double S0 = 1.0 / 12, S1 = 1.0 / 360, S2 = 1.0 / 1260, S3 = 1.0 / 1680, S4 = 1.0 / 1188;
  if (k <= 15.0) return std::lgamma(k + 1.0) - (k + 0.5) * std::log(k) + k - 0.5 * std::log(2.0 * kPi);
  const double kk = k * k;
  if (k > 500) return (S0 - S1 / kk) / k;
  if (k > 80) return (S0 - (S1 - S2 / kk) / kk) / k;
  if (k > 35) return (S0 - (S1 - (S2 - S3 / kk) / kk) / kk) / k;
  return (S0 - (S1 - (S2 - (S3 - S4 / kk) / kk) / kk) / kk) / k;
}

// k ln(k / m) + m - k >= 0 without cancellation (Loader 2000): near k = m, the series in
// v = (k - m) / (k + m) of 2 k (atanh v - v) - ... summed until it stops changing.
double bd0(double k, double m) {
  if (std::abs(k - m) < 0.1 * (k + m)) {
    const double v = (k - m) / (k + m), v2 = v * v;
    double s = (k - m) * v, ej = 2.0 * k * v;
    for (int j = 1; j < 1000; ++j) {
      ej *= v2;
      const double next = s + ej / double(2 * j + 1);
      if (next == s) return next;
      s = next;
    }
    return s;
  }
  return k * std::log(k / m) + m - k;
}

}  // namespace

double logPoissonPmf(double k, double lambda) {
  if (k == 0) return -lambda;
  return -stirlerr(k) - bd0(k, lambda) - 0.5 * std::log(2.0 * kPi * k);
}

double samplePoisson(Rng& rng, double lambda) {
  if (!(lambda > 0)) return 0.0;
  if (lambda < 30.0) {
    const double l = std::exp(-lambda);
    double k = 0, p = rng.uniform();
    while (p > l) {
      p *= rng.uniform();
      k += 1;
    }
    return k;
  }
  // PTRS (W. Hörmann, "The transformed rejection method for generating Poisson random
  // variables", Insurance: Mathematics and Economics 12, 1993).
  const double slam = std::sqrt(lambda);
  const double b = 0.931 + 2.53 * slam, a = -0.059 + 0.02483 * b;
  const double invalpha = 1.1239 + 1.1328 / (b - 3.4), vr = 0.9277 - 3.6224 / (b - 2.0);
  for (;;) {
    const double U = rng.uniform() - 0.5, V = rng.uniform();
    const double us = 0.5 - std::abs(U);
    const double k = std::floor((2.0 * a / us + b) * U + lambda + 0.43);
    if (us >= 0.07 && V <= vr) return k;
    if (k < 0 || (us < 0.013 && V > us)) continue;
    if (std::log(V) + std::log(invalpha) - std::log(a / (us * us) + b) <= logPoissonPmf(k, lambda)) return k;
  }
}

double NoiseModel::measure(Rng& rng, double power, double area_m2, double receiverResponsivity) const {
  const double q = kElementaryCharge_C, t = integrationTime_s, R = photodiodeResponsivity_A_W;
  const double optical = power / receiverResponsivity;
  const double nSig = R * optical * t / q;
  const double nBg = (R * ambientIrradiance_W_m2 * area_m2 + darkCurrent_A) * t / q;
  double n = nSig + nBg;
  if (shot) n = samplePoisson(rng, n);
  if (readNoise_e > 0) n += readNoise_e * sampleStandardNormal(rng);
  double measured = (n - nBg) * q / (R * t) * receiverResponsivity;
  if (adcBits > 0 && adcFullScale_W > 0) {
    const double levels = std::ldexp(1.0, adcBits) - 1.0;
    const double x = std::clamp(measured / adcFullScale_W, 0.0, 1.0);
    measured = std::round(x * levels) / levels * adcFullScale_W;
  }
  return measured;
}

double NoiseModel::sigma(double power, double area_m2, double receiverResponsivity) const {
  const double q = kElementaryCharge_C, t = integrationTime_s, R = photodiodeResponsivity_A_W;
  const double nSig = R * (std::max(power, 0.0) / receiverResponsivity) * t / q;
  const double nBg = (R * ambientIrradiance_W_m2 * area_m2 + darkCurrent_A) * t / q;
  const double electrons = std::sqrt((shot ? nSig + nBg : 0.0) + readNoise_e * readNoise_e);
  double s = electrons * (q / (R * t)) * receiverResponsivity;
  if (adcBits > 0 && adcFullScale_W > 0) {
    const double step = adcFullScale_W / (std::ldexp(1.0, adcBits) - 1.0);
    s = std::sqrt(s * s + step * step / 12.0);
  }
  return s;
}

}  // namespace glint::optics
