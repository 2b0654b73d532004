#pragma once
// The localisers by name (methods.h has the methods themselves): the one list that
// `--methods`, the gap study and the Python module read, with what each method supports.
//
// The closed forms (spheroid, sphere, hanebeck, trilateration, selig) are derived under the
// sum model of 000 eq. 1 for a planar array; asked to assume the product model (eq. 2) they
// answer Status::Unsupported with the reason. spheroid, sphere, trilateration and selig also
// need co-located emitters and receivers (000's sensor); hanebeck uses the exact foci. ml
// supports both models and any array.
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "glint/localizer/types.h"

namespace glint::localizer {

struct Method {
  using Fn = std::function<Estimate(const Array&, const Measurements&, const Options&)>;
  std::string name;
  Fn run;
  std::vector<ForwardModel> models{ForwardModel::Sum};  // the forward models it can assume
  bool closedForm = true;                               // a direct solution, no iteration
  std::string reference;                                // the paper and equations
  bool idealModel = true;  // assumes 000 eq. 1 / eq. 2: its ok estimates get the ideal model's identifiability test
  // Derived for 000's "sensor", an emitter and a receiver at one point: Status::Unsupported
  // when any sensor's emitter and receiver are more than 1e-9 of the array's diameter apart.
  bool colocatedOnly = false;

  bool supports(ForwardModel m) const;
  // run(), or Status::Unsupported (with the reason) when the method does not support o.model;
  // an ok estimate the readings do not fix becomes Status::Unidentifiable (identifiability.h).
  Estimate locate(const Array& a, const Measurements& m, const Options& o) const;
};

// Every method, in the order `all` runs them.
const std::vector<Method>& methods();
// nullptr when no method has that name.
const Method* findMethod(std::string_view name);
// "spheroid, sphere, hanebeck, trilateration, selig, ml" (for messages).
std::string methodNames();

// Batch form: powers (and stderr, when not null) are (positions x N^2), row-major over
// (emitter, receiver); one Estimate per row, by Method::locate.
std::vector<Estimate> locateBatch(const Method& method, const Array& a, const Eigen::MatrixXd& powers,
                                  const Eigen::MatrixXd* stderr_, const Options& o);

}  // namespace glint::localizer
