#pragma once
// The localisers of ../shared/papers/ (issue 3): not written yet. This module depends on
// optics and Eigen only.
#include <string>

namespace glint::localizer {

// Names of the methods this build implements (none yet).
std::string implementedMethods();

}  // namespace glint::localizer
