#pragma once
// Whether a position can be told from its readings at all (docs/localizers.md,
// "Identifiability").
//
// The readings of a layout are y_er = ln(g f_er(p)) over the pairs it measures, f from
// 000 eq. 1 or eq. 2 (or a calibrated model). A position is identifiable (locally) when the
// Jacobian J of y with respect to the unknowns — p, and ln g when the gain is unknown — has
// full column rank. The test: scale every column of J to unit length (the unknowns' units
// drop out), take its singular values sigma_1 >= ... >= sigma_k, and call the position
// unidentifiable when sigma_k < kRankThreshold sigma_1. An exact symmetry of the readings
// (below) gives sigma_k / sigma_1 at rounding level (1e-16 .. 1e-12); the threshold 1e-8
// leaves four orders of magnitude on either side: a layout that passes it is identifiable
// in exact arithmetic, its CRLB says how well.
//
// The exact symmetries (derived for co-located sensors, emitter and receiver at one point
// s_i, where both models read only d_i / g^(1/2) or d_i / g^(1/4), d_i = |p - s_i|):
//   - three co-located sensors and an unknown gain: three data for four unknowns, a curve of
//     solutions (000 Section VIII: "three sensors ... cannot determine r");
//   - co-located sensors on one circle (a square, 000 Section IX.A: the circumcentres
//     coincide) or one sphere, gain unknown: |p' - s_i| = lambda |p - s_i| has a curve of
//     solutions (p', lambda);
//   - sensors on one line (any gain): every position on a circle about the line reads alike.
// Every other rank deficiency is found numerically at the positions checked.
#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "glint/localizer/types.h"

namespace glint::localizer {

inline constexpr double kRankThreshold = 1e-8;
inline constexpr const char* kRankThresholdText = "1e-8";  // kRankThreshold as the notes print it

// sigma_min / sigma_max of J after scaling each column to unit length (0 when a column is
// zero or J has fewer rows than columns).
double relativeSingularValue(const Eigen::MatrixXd& J);
inline bool fullRank(const Eigen::MatrixXd& J) { return relativeSingularValue(J) >= kRankThreshold; }
// A sufficient test for fullRank, far cheaper than its SVD (a 4 x 4 Cholesky factorisation of
// the column-scaled Gram matrix less 1e-10 I): true only when relativeSingularValue(J) is
// provably above 4.9e-6; false means "ask the SVD". J up to 1024 x 4.
bool clearlyFullRank(const Eigen::MatrixXd& J);
// "the WHAT's Jacobian at the estimate has relative singular value RS (below 1e-8)": the
// note of an unidentifiable estimate.
std::string rankDeficiencyNote(const std::string& what, double rs);

// Which directed pairs (emitter e, receiver r) a test uses.
using PairMask = std::function<bool(std::size_t e, std::size_t r)>;

// The Jacobian of ln(g f_er(p)) over the masked pairs, columns (p, [ln g]).
Eigen::MatrixXd idealLogJacobian(const Array& a, ForwardModel model, const Vec3& p, bool gainUnknown, const PairMask& pairs);

// The exact symmetry of the layout with every pair measured (the list above, or too few
// pairs for the unknowns), in words; nullopt when none applies.
std::optional<std::string> layoutSymmetry(const Array& a, bool gainUnknown);

// The status an estimate at p gets from the readings m: Status::Ok when the ideal model's
// Jacobian over m's usable pairs has full rank, else Unidentifiable (with the note).
// Method::locate applies it to the ok estimates of every method that assumes the ideal
// model; the calibrated localiser tests its own Jacobian and the layout's symmetries.
Estimate checkIdentifiable(Estimate e, const Array& a, const Measurements& m, const Options& o);

struct LayoutIdentifiability {
  bool identifiable = true;
  std::string reason;            // why not; empty when identifiable
  std::size_t checked = 0;       // positions checked numerically
  std::size_t rankDeficient = 0; // of them, those whose Jacobian is rank-deficient
  double worstRelativeSingularValue = 1;  // smallest sigma_min / sigma_max over them
};

// The layout's identifiability with every pair measured, under `model` with the gain
// unknown or known: the exact symmetries above, then the Jacobian at `positions`.
LayoutIdentifiability layoutIdentifiability(const Array& a, ForwardModel model, bool gainUnknown,
                                            const std::vector<Vec3>& positions);

}  // namespace glint::localizer
