#pragma once
// The photodiode reading model (the optional [noise] table of the scene).
//
// A reading integrates for t seconds. With the optical signal P (W, the noise-free power of
// the measurement file divided by the receiver's responsivity), the ambient optical power
// P_amb = E_amb A on the aperture and the dark current I_d, the collected charge in
// electrons is
//     N = (R_pd (P + P_amb) + I_d) t / q,        R_pd the photodiode responsivity (A/W),
// with Poisson (shot) statistics when `shot` is on, plus Gaussian read noise of sigma_read
// electrons. The sensor subtracts the expected background (ambient + dark, an LED-off
// reference) and reports the signal in W-equivalent:
//     measured = (N_noisy - N_bg) q / (R_pd t) * responsivity_receiver,
// then, with adc_bits > 0, clamps to [0, full_scale] and quantises to 2^bits levels.
// Every draw comes from the caller's Rng; the samplers are our own (χ²-tested), never
// std::*_distribution.
#include <cstdint>

#include "glint/optics/rng.h"

namespace glint::optics {

inline constexpr double kElementaryCharge_C = 1.602176634e-19;

// Poisson variate with mean lambda: multiplication method below 30, Hörmann's transformed
// rejection (PTRS, 1993) above, whose acceptance test compares against logPoissonPmf. Exact
// for every lambda >= 0 (up to the spacing of doubles beyond 2^53).
double samplePoisson(Rng& rng, double lambda);
// ln(lambda^k e^-lambda / k!) for an integer k >= 0 and lambda > 0, accurate to rounding at
// any size: Loader's saddle-point form -stirlerr(k) - bd0(k, lambda) - ln(2 pi k) / 2
// (C. Loader, "Fast and accurate computation of binomial probabilities", 2000). The direct
// form k ln(lambda) - lambda - lgamma(k + 1) loses |k ln(lambda)| * 1e-16 to cancellation:
// a whole unit of the log at lambda = 1e15.
double logPoissonPmf(double k, double lambda);
// Standard normal variate (Box-Muller, one of the pair).
double sampleStandardNormal(Rng& rng);

struct NoiseModel {
  double integrationTime_s = 1e-3;
  double photodiodeResponsivity_A_W = 0.6;
  bool shot = true;
  double ambientIrradiance_W_m2 = 0.0;
  double darkCurrent_A = 0.0;
  double readNoise_e = 0.0;
  int adcBits = 0;                 // 0: no quantisation
  double adcFullScale_W = 0.0;     // W-equivalent at full scale (required when adcBits > 0)

  // One noisy reading for the noise-free `power` (W times the receiver's responsivity) of a
  // receiver with aperture area_m2 and responsivity receiverResponsivity.
  double measure(Rng& rng, double power, double area_m2, double receiverResponsivity) const;
  // The standard deviation of measure()'s reading of `power` (W-equivalent, as measure):
  //     sqrt(shot (N_sig + N_bg) + sigma_read^2) q / (R_pd t) * responsivity_receiver,
  // with, when the ADC quantises, its step^2 / 12 added to the variance (the uniform-error
  // approximation: good where the noise spans several steps; the clamps at 0 and full scale
  // are left out). A negative power counts as 0.
  double sigma(double power, double area_m2, double receiverResponsivity) const;
};

}  // namespace glint::optics
