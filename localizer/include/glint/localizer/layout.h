#pragma once
// Where to put the sensors: the geometry of 000 Section IX and of Ebrahimian and
// Scholtz (004), all in the sensors' plane frame or in 3-D world coordinates (metres, or any
// consistent unit: nothing here depends on the unit).
#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "glint/optics/vec.h"

namespace glint::localizer {

// Centre of the circle through a, b, c (000 Section IX.B: the intersection of the
// perpendicular bisectors); nullopt for (nearly) collinear points (twice-area below 1e-12
// of the squared longest side).
std::optional<Vec2> circumcentre(const Vec2& a, const Vec2& b, const Vec2& c);

// Every triangle i < j < k of the sensors with its circumcentre and circumradius.
struct TriangleCentre {
  std::array<int, 3> idx{};
  Vec2 centre = Vec2::Zero();
  double radius = 0;
};
std::vector<TriangleCentre> allCircumcentres(const std::vector<Vec2>& sensors);

// The quadrilateral of 000 Fig. 9 (sensors 1..4 in order around it): centre n is the
// circumcentre of the triangle (n-1, n, n+1), so centres n and n+1 lie on the perpendicular
// bisector of side (n, n+1). nullopt when a triangle is collinear.
std::optional<std::array<Vec2, 4>> quadrilateralCentres(const std::array<Vec2, 4>& sensors);

// 000 eq. 20: the 8 x 8 linear system M s = b for the sensors s = (x1, y1, ..., x4, y4)
// given the four centres; rows 1-4 are eq. 18 (side n ⟂ centre segment n), rows 5-8 eq. 19
// (the bisector passes through the side's midpoint). rank by SVD (singular values below
// 1e-10 of the largest, after scaling the centres to unit spread); degenerate when rank < 8
// (000: coinciding centres, or centres spanning a rectangle: rank 6).
struct Eq20 {
  Eigen::Matrix<double, 8, 8> M;
  Eigen::Matrix<double, 8, 1> b;
  int rank = 0;
  double conditionNumber = 0;
  std::optional<std::array<Vec2, 4>> sensors;  // the solution when not degenerate
};
Eq20 sensorsFromCentres(const std::array<Vec2, 4>& centres);

// Spread of points: sqrt(mean |x - mean|^2).
double spread(const std::vector<Vec2>& pts);
// The coincidence measure of the centres: spread(circumcentres of all triangles) /
// spread(sensors). 0 for a square (every centre coincides); glint warns below 0.05.
double centreCoincidence(const std::vector<Vec2>& sensors);
inline constexpr double kCentreCoincidenceWarning = 0.05;

// The intersection curve of triangle (a, b, c) through p (000 Sections V-VI, co-located
// sensors a, b, c): the points whose three cross-pair range sums s_ab, s_bc, s_ac keep their
// ratios (the unknown gain moves along it). Its unit tangent at p:
//     t = grad ln(s_ab / s_bc) x grad ln(s_ab / s_ac).
// (Lemma 11: its projection on the sensor plane lies on a line through the circumcentre.)
// Zero when the gradients are parallel.
Vec3 curveTangent(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& p);
// Acute angle (radians, 0..pi/2) between two tangents.
double curveAngle(const Vec3& t1, const Vec3& t2);

// 004, adapted to range sums: the position surface of range sum s_i (pair e_i, r_i) has
// error eps_i = Delta / |grad s_i| (004 eq. 3; |grad s| = 2 cos(angle e p r / 2)), Delta = 1.
// volume: the smallest volume eps_i eps_j eps_k / |det(n_i, n_j, n_k)| of the uncertainty
// parallelepiped over all triples of distinct surfaces (n the unit normals); product: 004
// eq. 11, eps_i eps_j eps_k of that triple (004 leaves the angles out of its criterion).
// Both infinite when every triple is coplanar. (The three smallest eps alone would always be
// the self pairs' 1/2: eq. 11 needs the triple that fixes the point.)
struct EbrahimianScholtz {
  double product = 0, volume = 0;
};
EbrahimianScholtz ebrahimianScholtz(const std::vector<Vec3>& emitters, const std::vector<Vec3>& receivers, const Vec3& p);

// 004 eq. 6 in general form: the area of the parallelogram of uncertainty of two time-
// difference lines (pairs (a, b) and (b, c), Delta t = 1) at x in the plane,
//     S = 1 / |g_ab x g_bc|,  g_ab = grad(|x - a| - |x - b|) = u_a - u_b (u: unit vectors
// from the sensors to x), which equals 1 / (4 sin alpha sin beta sin(alpha + beta)) with
// alpha, beta the half-angles a x b / 2 and b x c / 2. Infinite on a baseline extension.
double tdoaUncertaintyArea(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& x);

}  // namespace glint::localizer
