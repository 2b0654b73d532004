#include "glint/render/render.h"

#include <GL/osmesa.h>

namespace glint::render {

std::string osmesaVersion() {
  return std::to_string(OSMESA_MAJOR_VERSION) + "." + std::to_string(OSMESA_MINOR_VERSION) + "." +
         std::to_string(OSMESA_PATCH_VERSION);
}

}  // namespace glint::render
