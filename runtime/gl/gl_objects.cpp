#include "runtime/gl/gl_objects.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <vector>

namespace hullcap::gl {

namespace {

template <typename Handle, typename Gen>
Handle make(const EglContext& context, Gen gen, const char* what) {
  HULLCAP_CHECK(context.is_current(), "GL context must be current to create a {}", what);
  GLuint id = 0;
  gen(context.gl(), &id);
  if (id == 0) throw Error(fmt::format("OpenGL: cannot create a {}", what));
  return Handle(context, id);
}

}  // namespace

Texture make_texture(const EglContext& context) {
  return make<Texture>(
      context, [](const GlFunctions& gl, GLuint* id) { gl.GenTextures(1, id); }, "texture");
}

Framebuffer make_framebuffer(const EglContext& context) {
  return make<Framebuffer>(
      context, [](const GlFunctions& gl, GLuint* id) { gl.GenFramebuffers(1, id); }, "framebuffer");
}

Renderbuffer make_renderbuffer(const EglContext& context) {
  return make<Renderbuffer>(
      context, [](const GlFunctions& gl, GLuint* id) { gl.GenRenderbuffers(1, id); },
      "renderbuffer");
}

Buffer make_buffer(const EglContext& context) {
  return make<Buffer>(
      context, [](const GlFunctions& gl, GLuint* id) { gl.GenBuffers(1, id); }, "buffer");
}

VertexArray make_vertex_array(const EglContext& context) {
  return make<VertexArray>(
      context, [](const GlFunctions& gl, GLuint* id) { gl.GenVertexArrays(1, id); },
      "vertex array");
}

Shader compile_shader(const EglContext& context, GLenum stage, const std::string& source,
                      const std::string& name) {
  HULLCAP_CHECK(context.is_current(), "GL context must be current to compile '{}'", name);
  const GlFunctions& gl = context.gl();
  Shader shader(context, gl.CreateShader(stage));
  if (!shader) throw Error(fmt::format("OpenGL: cannot create shader '{}'", name));
  const std::string full = context.glsl_header() + source;
  const char* text = full.c_str();
  gl.ShaderSource(shader.get(), 1, &text, nullptr);
  gl.CompileShader(shader.get());
  GLint ok = GL_FALSE;
  gl.GetShaderiv(shader.get(), GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetShaderiv(shader.get(), GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(std::max(length, 1)), '\0');
    gl.GetShaderInfoLog(shader.get(), static_cast<GLsizei>(log.size()), nullptr, log.data());
    throw Error(fmt::format("OpenGL: shader '{}' does not compile on {} ({}): {}", name,
                            context.info().gl_renderer, context.info().gl_version, log.data()));
  }
  return shader;
}

Program link_program(const EglContext& context, std::initializer_list<const Shader*> shaders,
                     const std::string& name) {
  HULLCAP_CHECK(context.is_current(), "GL context must be current to link '{}'", name);
  const GlFunctions& gl = context.gl();
  Program program(context, gl.CreateProgram());
  if (!program) throw Error(fmt::format("OpenGL: cannot create program '{}'", name));
  for (const Shader* s : shaders) gl.AttachShader(program.get(), s->get());
  gl.LinkProgram(program.get());
  GLint ok = GL_FALSE;
  gl.GetProgramiv(program.get(), GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetProgramiv(program.get(), GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(std::max(length, 1)), '\0');
    gl.GetProgramInfoLog(program.get(), static_cast<GLsizei>(log.size()), nullptr, log.data());
    throw Error(fmt::format("OpenGL: program '{}' does not link: {}", name, log.data()));
  }
  return program;
}

void check_framebuffer(const EglContext& context, const char* what) {
  const GLenum status = context.gl().CheckFramebufferStatus(GL_DRAW_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    throw Error(
        fmt::format("OpenGL: framebuffer for {} incomplete (status 0x{:04x})", what, status));
  }
}

}  // namespace hullcap::gl
