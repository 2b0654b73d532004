// The OpenGL plugin (gl_pass.h): $GLINT_RENDER_GL, beside libglint_render, the build
// tree's, the installed one (glint/optics/plugin.h).
#include "gl_pass.h"

#include "glint/optics/plugin.h"

namespace glint::render::gl {

namespace {
std::vector<std::string> where() {
  return pluginCandidates(GLINT_RENDER_GL_NAME, "GLINT_RENDER_GL", reinterpret_cast<const void*>(&where),
                          {GLINT_RENDER_GL_BUILD, GLINT_RENDER_GL_INSTALL});
}
}  // namespace

const Plugin& plugin() { return pluginTable<Plugin>("render: the OpenGL renderer", &where, kPluginSymbol, kPluginAbi); }

}  // namespace glint::render::gl
