#include <embree3/rtcore.h>

#include "glint/raytrace/sweep.h"

namespace glint::raytrace {

std::string embreeVersion() { return RTC_VERSION_STRING; }

}  // namespace glint::raytrace
