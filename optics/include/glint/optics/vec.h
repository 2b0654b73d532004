#pragma once
// Vector types and the local shading frame used by every optics model.
//
// Frame convention (pbrt-v4 style): in a local frame the surface normal, emitter axis or
// receiver axis is +z; all directions are unit vectors pointing *away* from the surface
// (both the incident direction wi, towards the light, and the outgoing direction wo).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <string>

namespace glint {

using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kInvPi = 1.0 / kPi;

inline double degToRad(double deg) { return deg * (kPi / 180.0); }
inline double radToDeg(double rad) { return rad * (180.0 / kPi); }

std::string toString(const Vec3& v);

namespace optics {

// Orthonormal frame with z = n (Duff et al. 2017, "Building an orthonormal basis,
// revisited"). \warning n must be normalised.
class Frame {
public:
  Frame() : m_s(1, 0, 0), m_t(0, 1, 0), m_n(0, 0, 1) {}
  [[gnu::always_inline]] explicit Frame(const Vec3& n) : m_n(n) {
    const double sign = std::copysign(1.0, n.z());
    const double a = -1.0 / (sign + n.z());
    const double b = n.x() * n.y() * a;
    m_s = Vec3(1.0 + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
    m_t = Vec3(b, sign + n.y() * n.y() * a, -n.y());
  }
  [[gnu::always_inline]] Vec3 toLocal(const Vec3& v) const { return Vec3(v.dot(m_s), v.dot(m_t), v.dot(m_n)); }
  // Written out component by component (the sums in the order of m_s x + m_t y + m_n z): a
  // call-free expression in the samplers' inner loops.
  [[gnu::always_inline]] Vec3 toWorld(const Vec3& v) const {
    return Vec3(m_s.x() * v.x() + m_t.x() * v.y() + m_n.x() * v.z(), m_s.y() * v.x() + m_t.y() * v.y() + m_n.y() * v.z(),
                m_s.z() * v.x() + m_t.z() * v.y() + m_n.z() * v.z());
  }
  const Vec3& normal() const { return m_n; }

private:
  Vec3 m_s, m_t, m_n;
};

// Mirror reflection of a direction pointing away from the surface about the local +z axis.
inline Vec3 reflectLocal(const Vec3& w) { return Vec3(-w.x(), -w.y(), w.z()); }
// Mirror reflection of w (pointing away) about the unit normal n.
inline Vec3 reflect(const Vec3& w, const Vec3& n) { return 2.0 * w.dot(n) * n - w; }

}  // namespace optics
}  // namespace glint
