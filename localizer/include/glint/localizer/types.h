#pragma once
// Plain inputs and outputs of the localisers. localizer/ depends on optics and Eigen only:
// it takes positions and a measurement matrix, never a scene or a ray tracer, so it runs on
// measurements from a real sensor.
#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "glint/optics/ideal.h"
#include "glint/optics/vec.h"

namespace glint::localizer {

// What element i of an array carries: an emitter and a receiver (000's "sensor"), or only one
// of them (a board of 3 LEDs around one photodiode has 4 elements: 3 Emitter, 1 Receiver).
enum class Part : unsigned char { Both, Emitter, Receiver };

// The sensor array: element i has emitter emitters[i] and receiver receivers[i] (metres); an
// element with one part has both positions at that part. The readings are indexed
// (emitter element, receiver element); measures(e, r) says whether the electronics measure
// that pair: e emits, r receives and (pairs not empty) pairs[e * size() + r] is set.
struct Array {
  std::vector<std::string> names;
  std::vector<Vec3> emitters;
  std::vector<Vec3> receivers;
  std::vector<Part> parts;                 // empty: every element is Both
  std::vector<unsigned char> pairs;        // size()^2, row-major (emitter, receiver); empty: all
  // The side the sensors face (the sum of their axes; any length): the localisers' solutions
  // lie on it (PlaneFrame). Zero: not known, and the world +z side is taken.
  Vec3 facing = Vec3::Zero();
  std::size_t size() const { return names.size(); }
  bool emits(std::size_t i) const { return parts.empty() || parts[i] != Part::Receiver; }
  bool receives(std::size_t i) const { return parts.empty() || parts[i] != Part::Emitter; }
  bool measures(std::size_t e, std::size_t r) const {
    return emits(e) && receives(r) && (pairs.empty() || pairs[e * size() + r] != 0);
  }
  std::size_t pairCount() const;  // the pairs measured
  // Every element an emitter and a receiver, at one point within `tol` metres.
  bool colocated(double tol) const;
  // The "sensor" position of 000 (emitter and receiver side by side): their midpoint.
  Vec3 sensor(std::size_t i) const { return 0.5 * (emitters[i] + receivers[i]); }
  int indexOf(const std::string& name) const;
  double diameter() const;  // largest distance between any two emitter/receiver positions
};

// One position's readings: power(e, r) is what receiver r reported for emitter e (W, or any
// unit proportional to it); NaN marks a missing or unusable reading. stderr(e, r) is its
// standard error (0 or NaN: unknown).
struct Measurements {
  Eigen::MatrixXd power;
  Eigen::MatrixXd stderr_;
  std::optional<Vec3> truth;  // the true reference point, when the file carries it
  explicit Measurements(std::size_t n = 0)
      : power(Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n), std::nan(""))),
        stderr_(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n))) {}
  bool usable(std::size_t e, std::size_t r) const;
};

// The assumed forward model: 000 eq. 1 (sum) or eq. 2 (product), optics/ideal.h.
using ForwardModel = optics::IdealModel;

// Noise on the powers, for weights and bounds: sigma = rel * P or sigma = abs.
struct NoiseModel {
  double rel = 0.0;
  double abs = 0.0;
  double sigma(double power) const { return rel > 0.0 ? rel * power : abs; }
};

struct Options {
  ForwardModel model = ForwardModel::Sum;
  std::optional<double> gain;      // known gain g (W m^2 for sum); unknown when empty
  std::optional<NoiseModel> noise; // overrides the per-reading stderr for weights
};

// unsupported: the method's derivation does not cover the request (registry.h says what each
// method supports; the note gives the reason). unidentifiable: the readings do not fix the
// position (identifiability.h: the model's Jacobian at the estimate is rank-deficient).
enum class Status { Ok, Inadmissible, Degenerate, Insufficient, Failed, Unsupported, Unidentifiable };
inline constexpr Status kStatuses[] = {Status::Ok,     Status::Inadmissible, Status::Degenerate,    Status::Insufficient,
                                       Status::Failed, Status::Unsupported,  Status::Unidentifiable};
const char* statusName(Status s);

struct Estimate {
  Status status = Status::Failed;
  Vec3 position = Vec3::Zero();  // metres, valid when status == Ok
  double scale = 0.0;            // the estimated (or known) gain g
  double residual = 0.0;         // the method's own misfit (documented per method)
  std::string note;              // why a non-ok status was given
  std::optional<Eigen::Matrix3d> covariance;  // ml: position block of the inverse Fisher matrix (m^2)
  // ml and calibrated: the goodness of fit, P(chi^2_dof >= the sum of the squared normalised
  // residuals at the estimate), dof = usable readings - unknowns. NaN for the other methods,
  // when dof = 0, or when a sigma was the 1 % default rather than the noise model or the
  // reading's standard error (the sum is then no chi^2).
  double fitP = std::numeric_limits<double>::quiet_NaN();
  static Estimate fail(Status s, std::string why) {
    Estimate e;
    e.status = s;
    e.note = std::move(why);
    return e;
  }
};

}  // namespace glint::localizer
