// Special functions of the statistics glint reports.
#pragma once

namespace glint::optics {

// The regularised upper incomplete gamma function Q(a, x) = Gamma(a, x) / Gamma(a), a > 0:
// the series for x < a + 1, else the continued fraction by Lentz's method (Numerical
// Recipes, 3rd ed., 6.2), to ~1e-15 relative. Q(a, x) = 1 for x <= 0.
double gammaQ(double a, double x);

// The chi-square survival function: P(X >= x) for X ~ chi^2 with `dof` > 0 degrees of freedom,
// Q(dof / 2, x / 2).
inline double chiSquareSurvival(double x, double dof) { return gammaQ(0.5 * dof, 0.5 * x); }

}  // namespace glint::optics
