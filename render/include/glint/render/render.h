#pragma once
// Off-screen snapshots and plots (issue 6): not written yet. Only this module links OSMesa.
#include <string>

namespace glint::render {

// The OSMesa library version this build links (major.minor.patch).
std::string osmesaVersion();

}  // namespace glint::render
