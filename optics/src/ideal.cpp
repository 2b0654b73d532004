#include "glint/optics/ideal.h"

namespace glint::optics {

const char* idealModelName(IdealModel m) { return m == IdealModel::Sum ? "sum" : "product"; }

std::optional<IdealModel> parseIdealModel(std::string_view name) {
  if (name == "sum") return IdealModel::Sum;
  if (name == "product") return IdealModel::Product;
  return std::nullopt;
}

}  // namespace glint::optics
