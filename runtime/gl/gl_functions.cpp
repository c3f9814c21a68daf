#include "runtime/gl/gl_functions.hpp"

#include "runtime/core/error.hpp"

#include <EGL/egl.h>

#include <fmt/format.h>

namespace hullcap::gl {

bool load_gl_functions(GlFunctions& gl, std::string* missing) {
  bool ok = true;
#define HULLCAP_GL_LOAD(type, name)                                             \
  gl.name = reinterpret_cast<type>(eglGetProcAddress("gl" #name)); /* NOLINT */ \
  if (gl.name == nullptr && ok) {                                               \
    ok = false;                                                                 \
    if (missing != nullptr) *missing = "gl" #name;                              \
  }
  HULLCAP_GL_FUNCTIONS(HULLCAP_GL_LOAD)
#undef HULLCAP_GL_LOAD
  return ok;
}

const char* gl_error_name(GLenum error) {
  switch (error) {
    case GL_NO_ERROR:
      return "GL_NO_ERROR";
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    default:
      return "unknown GL error";
  }
}

void check_gl(const GlFunctions& gl, const char* what) {
  std::string errors;
  // glGetError returns one flag per call; a lost context can return errors
  // forever, hence the bound.
  for (int i = 0; i < 16; ++i) {
    const GLenum e = gl.GetError();
    if (e == GL_NO_ERROR) break;
    if (!errors.empty()) errors += ", ";
    errors += fmt::format("{} (0x{:04x})", gl_error_name(e), e);
  }
  if (!errors.empty()) throw Error(fmt::format("OpenGL error after {}: {}", what, errors));
}

}  // namespace hullcap::gl
