// The snapshot's OpenGL pass on OSMesa (gl_pass.h): one OpenGL 3.3 core context per call,
// one shader, one VBO per batch. Built as the plugin libglint_render_gl.so.
#define GL_GLEXT_PROTOTYPES 1
#include "gl_pass.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <cstddef>
#include <exception>
#include <memory>
#include <stdexcept>

namespace glint::render::gl {

namespace {

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec4 aColour;
uniform mat4 uMvp;
out vec3 vN;
out vec4 vC;
out vec3 vP;
void main() {
  vN = aNormal;
  vC = aColour;
  vP = aPos;
  gl_Position = uMvp * vec4(aPos, 1.0);
}
)";

const char* kFragmentShader = R"(#version 330 core
in vec3 vN;
in vec4 vC;
in vec3 vP;
uniform int uLit;
uniform vec3 uEye;
uniform vec3 uKey;
out vec4 oColour;
void main() {
  vec3 c = vC.rgb;
  if (uLit == 1) {
    vec3 n = normalize(vN);
    vec3 v = normalize(uEye - vP);
    if (dot(n, v) < 0.0) n = -n;
    float d = max(dot(n, uKey), 0.0);
    float h = max(dot(n, v), 0.0);
    float s = pow(max(dot(reflect(-uKey, n), v), 0.0), 40.0);
    c = c * (0.30 + 0.40 * d + 0.30 * h) + vec3(0.20 * s);
  }
  oColour = vec4(min(c, vec3(1.0)), vC.a);
}
)";

GLuint compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("render: shader compile failed: ") + log);
  }
  return s;
}

struct ContextDeleter {
  void operator()(osmesa_context* c) const { OSMesaDestroyContext(c); }
};
using ContextPtr = std::unique_ptr<osmesa_context, ContextDeleter>;

ContextPtr makeContext() {
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                         OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                         OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  ContextPtr c(OSMesaCreateContextAttribs(attribs, nullptr));
  if (!c) throw std::runtime_error("render: OSMesa could not create an OpenGL 3.3 core-profile context");
  return c;
}

// Draws the pass into rgba (gl_pass.h). Throws std::runtime_error on any GL failure.
void drawPass(const Pass& pass, std::uint8_t* rgba) {
  const int W = pass.width, H = pass.height;
  ContextPtr ctx = makeContext();
  if (!OSMesaMakeCurrent(ctx.get(), rgba, GL_UNSIGNED_BYTE, W, H))
    throw std::runtime_error("render: OSMesaMakeCurrent failed for " + std::to_string(W) + "x" + std::to_string(H));
  const GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader), fs = compile(GL_FRAGMENT_SHADER, kFragmentShader);
  const GLuint prog = glCreateProgram();
  glAttachShader(prog, vs), glAttachShader(prog, fs);
  glLinkProgram(prog);
  GLint linked = 0;
  glGetProgramiv(prog, GL_LINK_STATUS, &linked);
  if (!linked) throw std::runtime_error("render: shader link failed");
  glUseProgram(prog);
  glViewport(0, 0, W, H);
  glClearColor(pass.background[0], pass.background[1], pass.background[2], 1.0f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glUniformMatrix4fv(glGetUniformLocation(prog, "uMvp"), 1, GL_FALSE, pass.mvp);
  glUniform3f(glGetUniformLocation(prog, "uEye"), pass.eye[0], pass.eye[1], pass.eye[2]);
  glUniform3f(glGetUniformLocation(prog, "uKey"), pass.key[0], pass.key[1], pass.key[2]);
  const GLint litLoc = glGetUniformLocation(prog, "uLit");

  GLuint vao = 0;
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  GLuint vbo = 0;
  glGenBuffers(1, &vbo);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glEnableVertexAttribArray(0), glEnableVertexAttribArray(1), glEnableVertexAttribArray(2);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, p)));
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, n)));
  glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, c)));
  GLfloat widthRange[2] = {1, 1};
  glGetFloatv(GL_ALIASED_LINE_WIDTH_RANGE, widthRange);
  auto draw = [&](const Batch& b) {
    if (b.v.empty()) return;
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(b.v.size() * sizeof(Vertex)), b.v.data(), GL_STREAM_DRAW);
    glUniform1i(litLoc, b.lit ? 1 : 0);
    if (b.lines) glLineWidth(std::clamp(b.lineWidth * float(pass.supersample), widthRange[0], widthRange[1]));
    glDrawArrays(b.lines ? GL_LINES : GL_TRIANGLES, 0, GLsizei(b.v.size()));
  };
  for (const auto& b : *pass.opaque) draw(b);
  for (const auto& b : *pass.lines) draw(b);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  for (const auto& b : *pass.translucent) draw(b);
  glDisable(GL_BLEND);
  for (const std::size_t k : *pass.onTop) draw((*pass.opaque)[k]);  // the same depths: LEQUAL passes where nothing opaque is nearer
  glFinish();
  const GLenum err = glGetError();
  glDeleteBuffers(1, &vbo);
  glDeleteVertexArrays(1, &vao);
  glDeleteProgram(prog), glDeleteShader(vs), glDeleteShader(fs);
  if (err != GL_NO_ERROR) throw std::runtime_error("render: OpenGL error " + std::to_string(err));
}

bool draw(const Pass& pass, std::uint8_t* rgba, std::string& error) {
  try {
    drawPass(pass, rgba);
    return true;
  } catch (const std::exception& e) {
    error = e.what();
    return false;
  }
}

std::string info() {
  try {
    ContextPtr ctx = makeContext();
    std::vector<std::uint8_t> buf(16 * 16 * 4);
    if (!OSMesaMakeCurrent(ctx.get(), buf.data(), GL_UNSIGNED_BYTE, 16, 16)) return "OSMesa: cannot make current";
    const auto* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    return std::string(v ? v : "?") + " | " + (r ? r : "?");
  } catch (const std::exception& e) {
    return e.what();
  }
}

const Plugin kPlugin{kPluginAbi, &draw, &info};

}  // namespace

}  // namespace glint::render::gl

extern "C" __attribute__((visibility("default"))) const void* glint_render_gl_plugin() {
  return &glint::render::gl::kPlugin;
}
