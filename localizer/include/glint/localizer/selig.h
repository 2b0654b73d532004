#pragma once
// Selig's tetracyclic (2-D) and pentaspherical (3-D) coordinates, ../shared/papers/003.
//
// A circle (sphere) with centre c and radius rho is the homogeneous vector
//     c° = (sqrt2 c_x, sqrt2 c_y[, sqrt2 c_z], 1, |c|^2 - rho^2)        (003 Section 2.1)
// and with J = I ⊕ [[0, -1], [-1, 0]], k°^T J c° = rho_k^2 + rho_c^2 - |k - c|^2; points are
// the zero-radius spheres k°^T J k° = 0 (eq. 2).
#include <Eigen/Core>
#include <array>
#include <optional>

#include "glint/optics/vec.h"

namespace glint::localizer {

// 003 Section 2.2-2.3: three beacons, the determinant solution and the radius^2 of the
// common perpendicular circle (an error indicator: 0 for consistent data; negative when the
// circle is imaginary). nullopt for collinear beacons.
// Section 2.3 prints rho^2 = (det1^2 + det2^2 - 8 A det3) / (16 A^2); Cramer's rule on eq. 4
// gives rho^2 - X^2 - Y^2 = det3 / (2 A), i.e. +8 A det3: the printed sign is wrong (a test
// shows it). rho2 uses the derived sign; rho2Printed is the formula as printed.
struct SeligDeterminant {
  Vec2 position;
  double rho2;         // (det1^2 + det2^2 + 8 A det3) / (16 A^2)
  double rho2Printed;  // (det1^2 + det2^2 - 8 A det3) / (16 A^2), as printed
  double rho2Direct;   // |p - c_1|^2 - d_1^2, the same quantity computed directly
};
std::optional<SeligDeterminant> seligDeterminant2D(const std::array<Vec2, 3>& beacons, const std::array<double, 3>& d);

// 003 Section 2.4 in pentaspherical form: minimise Phi = (1/n) sum r_i^2, r_i = k°^T J c°_i,
// subject to the zero-radius constraint, as the generalised eigenproblem det(Q + lambda J) = 0.
// Sphere i has centre c_i and radius^2 = u * beta_i; with an unknown gain u is an unknown and
// enters linearly through k6 = u k4 (see selig.cpp). Returns the position, u and Phi.
struct SeligSolution {
  Vec3 position;
  double u;
  double phi;
};
std::optional<SeligSolution> seligPentaspherical(const std::vector<Vec3>& centres, const std::vector<double>& beta,
                                                 std::optional<double> knownU, bool planar);

}  // namespace glint::localizer
