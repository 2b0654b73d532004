#pragma once
// The localisers. Every method takes the array, one position's measurements and
// the options, and returns an Estimate; none throws on bad numbers (a status says why).
//
// Conventions shared by all methods:
// - w = P^(-1/2). Under the sum model (000 eq. 1) w is proportional to the range sum:
//   s = c w with c = sqrt(g). A pair read in both directions is combined by averaging its
//   two powers (inverse-variance weighted when both have a standard error).
// - The closed forms (spheroid, sphere, hanebeck, trilateration, selig) assume the sum model and a
//   planar array; they work in the array's plane frame (origin at the centroid, normal
//   towards world +z) and return the solution on the +z side. spheroid, sphere,
//   trilateration and selig work on each sensor as one point, the midpoint of its emitter
//   and receiver (000's "sensor"); called through the registry (Method::locate) they refuse
//   arrays whose emitters and receivers are apart. hanebeck and ml use the emitter and
//   receiver positions as they are.
// - status: ok, inadmissible (no real intersection: 000 Lemma 4 / Theorem 7, or z^2 < 0),
//   degenerate (collinear sensors, coincident circumcentres, a rank-deficient system),
//   insufficient (too few usable pairs), failed (no convergence); Method::locate adds
//   unsupported and unidentifiable (registry.h, identifiability.h).
#include <functional>
#include <string>
#include <vector>

#include "glint/localizer/types.h"

namespace glint::localizer {

// 000 Sections V-VIII on the cross pairs (eq. 9, 14). residual: RMS distance (m) of the
// triangles' points from their mean at the chosen gain (0 for a single triangle).
Estimate locateSpheroid(const Array& a, const Measurements& m, const Options& o);
// The same on the self pairs (eq. 13, 15).
Estimate locateSphere(const Array& a, const Measurements& m, const Options& o);
// 002 eqs. 0.5-0.11: linearised range least squares on the self pairs (range = s/2), with
// the gain as a linear unknown (c^2) when it is not known. residual: RMS range misfit (m).
Estimate locateTrilateration(const Array& a, const Measurements& m, const Options& o);
// 001 eqs. 1-7 generalised to many emitters and adapted to a planar array (header of
// hanebeck.cpp). residual: RMS range-sum misfit (m).
Estimate locateHanebeck(const Array& a, const Measurements& m, const Options& o);
// 003 Section 2.4 in pentaspherical form on the self-pair spheres (selig.h, selig.cpp).
// residual: sqrt(Phi), Phi the mean squared residual r_i = rho_i^2 - |p - c_i|^2 (m^2).
Estimate locateSelig(const Array& a, const Measurements& m, const Options& o);
// Maximum likelihood: Levenberg-Marquardt on the powers under o.model, started from the best
// closed form plus restarts. residual: RMS of the normalised power residuals.
Estimate locateMaximumLikelihood(const Array& a, const Measurements& m, const Options& o);

// The registry of methods (what each supports, batch runs): registry.h.

}  // namespace glint::localizer
