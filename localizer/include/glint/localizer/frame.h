#pragma once
// The plane frame of a sensor array, and the per-position quantities every closed form uses.
#include <optional>
#include <span>

#include "glint/localizer/types.h"

namespace glint::localizer {

// Origin at the centroid of the emitter and receiver positions, z along the plane normal,
// oriented to the side the sensors face (Array::facing); when the array does not say, or
// faces along its plane, towards world +z (towards +x, then +y if the plane is vertical).
struct PlaneFrame {
  Vec3 origin = Vec3::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // rows: local axes in world coordinates
  bool planar = true;     // every point within 1e-9 of the diameter from the plane
  bool collinear = false;
  Vec3 toLocal(const Vec3& w) const { return R * (w - origin); }
  Vec3 toWorld(const Vec3& l) const { return R.transpose() * l + origin; }
  static PlaneFrame of(const Array& a);
};

// w = P^(-1/2) per directed pair, and the pair-combined symmetric matrix; NaN = missing.
struct PairW {
  Eigen::MatrixXd directed;   // w(e, r)
  Eigen::MatrixXd combined;   // symmetric: both directions averaged in power
  Eigen::MatrixXd sigmaPower; // sigma of each directed reading (NaN: unknown)
  static PairW of(const Measurements& m, const std::optional<NoiseModel>& noise);
};

// ilogb of the largest finite positive value in xs (0 if there is none). Dividing by 2 to
// that power is exact and brings the largest to [1, 2): the weights 1 / sigma^2 computed from
// sigmas so scaled neither overflow nor underflow at any noise level, and where nothing
// overflows they have the digits of the unscaled ones (a power of two commutes with rounding).
int exponentOfLargest(std::span<const double> xs);

}  // namespace glint::localizer
