#pragma once
// la Cour-Harbo's three-sensor intersection functions, ../shared/papers/000 Sections V-VI.
//
// Definition 1: three sensors P, Q, S in the plane, counter-clockwise, Q at the largest
// (obtuse, if any) angle. With q = P - S and p = Q - S, theta is the angle of q
// (theta = sign(q2) arccos(q1/|q|)), G(theta) the clockwise rotation by theta, and
//     G(theta) q = 2 gamma (d1, 0),   G(theta) p = 2 gamma (d2, 1),   d1 >= d2 >= 0.
// The restricted frame ("PQS", Section V.C) is world = gamma G(-theta) X~ + S: there
// S = (0, 0), P = (2 d1, 0), Q = (2 d2, 2).
//
// The measurements w1 (pair PQ), w2 (QS), w3 (PS) are proportional to the range sums; the
// spheroids of eqs. 6-8 have semimajor axes w_k r, so in the restricted frame the distances
// from the intersection point to P, Q, S are
//     rho_P = r (w1 + w3 - w2),  rho_Q = r (w1 + w2 - w3),  rho_S = r (w2 + w3 - w1),
// and the spheroid intersection is the intersection of three spheres (Lemma 12, the link to
// eqs. 10-12: v = (w1 + w3 - w2, w1 + w2 - w3, w2 + w3 - w1)). Writing rho_k = a_k r and
// u = r^2, the point (eq. 9 / eq. 13) is
//     x = x0 + x1 u,   y = y0 + y1 u,   z = sqrt(A u^2 + B u + C)
// with x0 = d1, y0 = 1 - d1 d2 + d2^2 (the circumcentre, Lemma 11), x1 = (a_S^2 - a_P^2)/(4 d1),
// y1 = (a_S^2 - a_Q^2)/4 - d2 x1, A = -(x1^2 + y1^2), B = a_S^2 - 2 (x0 x1 + y0 y1),
// C = -(x0^2 + y0^2). These equal the printed A, B, C of eq. 9 divided by d1^2 (a test
// compares both). The intersection exists (Lemma 4 / Theorem 7) iff every a_k >= 0 and
// A u^2 + B u + C >= 0: u in the interval between the two positive roots.
//
// With w = P^(-1/2) = s / c (s the world range sum, c = sqrt(gain)), r = c / (2 gamma): the
// r parameter of each triangle carries 1/(2 gamma), the gain is common to all triangles.
#include <array>
#include <optional>
#include <string>

#include "glint/optics/vec.h"

namespace glint::localizer {

struct Triangle {
  std::array<int, 3> pqs{};  // indices of P, Q, S into the caller's point list
  double theta = 0, gamma = 0, d1 = 0, d2 = 0;
  Vec2 S = Vec2::Zero();
  Vec2 circumcentre = Vec2::Zero();  // world frame

  // Definition 1 with automatic ordering; nullopt when the three points are (nearly)
  // collinear (relative tolerance 1e-9 on the twice-area over the squared longest side).
  static std::optional<Triangle> make(const Vec2& a, const Vec2& b, const Vec2& c, std::array<int, 3> idx);

  // Restricted frame <-> world (x, y), z scaled by gamma.
  Vec3 toWorld(const Vec3& restricted) const;
  Vec3 toRestricted(const Vec3& world) const;
  std::string toString() const;
};

// The curve of one triangle for distances rho_k = a_k r in the restricted frame.
struct IntersectionCurve {
  double x0, x1, y0, y1, A, B, C;
  bool nonNegative;  // all a_k >= 0

  // z^2 at u = r^2 (may be negative: no intersection).
  double z2(double u) const { return (A * u + B) * u + C; }
  // The admissible interval of u = r^2, if any (Lemma 4). hi may be +inf when A == 0.
  std::optional<std::pair<double, double>> admissibleU() const;
  // The restricted-frame point at u, z clamped at 0 when z^2 < 0.
  Vec3 pointClamped(double u) const;
  // Lemma 11: the curve lies on a circle centred in the plane z = 0 of the restricted frame:
  // centre (x0, y0) + (x1, y1) B / (2 L^2), L^2 = x1^2 + y1^2, radius^2 = (B^2 - 4 A C) / (-4 A).
  // nullopt when L = 0 (the point is above the circumcentre for every r).
  struct Circle {
    Vec3 centre;
    double radius;
    Vec3 axisInPlane;  // unit direction of the projected line
  };
  std::optional<Circle> circle() const;
};

// Spheroid curve from the cross-pair measurements w = (w1 = PQ, w2 = QS, w3 = PS).
IntersectionCurve spheroidCurve(const Triangle& t, const Eigen::Vector3d& w);
// Sphere curve from the self-pair measurements v = (v_P, v_Q, v_S) (eq. 13).
IntersectionCurve sphereCurve(const Triangle& t, const Eigen::Vector3d& v);

// The printed coefficients of eq. 9 (A^Delta, B^Delta, C^Delta), for comparison in tests.
Eigen::Vector3d printedEq9Coefficients(const Triangle& t, const Eigen::Vector3d& w);

}  // namespace glint::localizer
