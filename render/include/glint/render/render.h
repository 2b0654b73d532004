#pragma once
// glint::render: off-screen snapshots (snapshot.h), plots (plot.h), images (image.h). Only
// this module links OSMesa.
#include <string>

namespace glint::render {

// The OSMesa library version this build links (major.minor.patch).
std::string osmesaVersion();

}  // namespace glint::render
