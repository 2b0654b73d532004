// The OpenGL pass of a snapshot: the only code of glint that needs OSMesa (and, through it,
// LLVM: most of a process's start-up time and memory). It is built as a plugin,
// libglint_render_gl.so, that render opens with dlopen the first time a picture is drawn
// (gl_loader.cpp), so a command that draws nothing never maps OSMesa.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace glint::render::gl {

// World positions already shifted by the scene extent's centre (floats keep centimetre
// scenes' precision), normals, straight RGBA colours in [0, 1].
struct Vertex {
  float p[3], n[3], c[4];
};

struct Batch {
  std::vector<Vertex> v;
  bool lines = false;      // GL_LINES of vertex pairs; otherwise GL_TRIANGLES
  bool lit = true;         // shaded by the key light and the eye; otherwise the flat colour
  float lineWidth = 1.0f;  // output pixels (scaled by the supersampling factor)
};

// One frame: opaque batches, then lines, then the translucent ones blended (no depth
// writes), then the opaque batches listed in onTop again with LEQUAL depths.
struct Pass {
  int width = 0, height = 0;  // the GL buffer's pixels (the image's times the supersampling)
  int supersample = 1;
  float background[3] = {1, 1, 1};
  float mvp[16] = {};  // column-major, applied to Vertex::p
  float eye[3] = {}, key[3] = {};  // the eye (shifted like the vertices) and the key light's direction
  const std::vector<Batch>* opaque = nullptr;
  const std::vector<Batch>* lines = nullptr;
  const std::vector<Batch>* translucent = nullptr;
  const std::vector<std::size_t>* onTop = nullptr;
};

// The plugin's entry points. draw fills rgba (width * height * 4 bytes, rows bottom-up, as
// OpenGL reads them) and returns true, or returns false with the reason in error. info
// returns "GL_VERSION | GL_RENDERER".
struct Plugin {
  int abi;
  bool (*draw)(const Pass& pass, std::uint8_t* rgba, std::string& error);
  std::string (*info)();
};
inline constexpr int kPluginAbi = 1;
inline constexpr const char* kPluginSymbol = "glint_render_gl_plugin";

// The plugin, loaded once per process (thread-safe). Throws std::runtime_error naming every
// path it tried and dlerror()'s reason when it cannot be loaded.
const Plugin& plugin();

}  // namespace glint::render::gl
