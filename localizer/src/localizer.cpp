#include "glint/localizer/localizer.h"

namespace glint::localizer {

std::string implementedMethods() { return ""; }

}  // namespace glint::localizer
