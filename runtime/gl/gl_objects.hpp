// RAII owners for GL objects (shaders, programs, textures, framebuffers,
// buffers, vertex arrays) and shader compile/link helpers with readable logs.
// An object is deleted only while its context is current on the calling
// thread; otherwise it is left to the context's own destruction, which frees
// everything the context owns (so a stray destructor never deletes another
// context's object of the same name).
#pragma once

#include "runtime/gl/egl_context.hpp"

#include <initializer_list>
#include <string>
#include <utility>

namespace hullcap::gl {

template <typename Traits>
class GlHandle {
 public:
  GlHandle() = default;
  GlHandle(const EglContext& context, GLuint id) : context_(&context), id_(id) {}
  GlHandle(const GlHandle&) = delete;
  GlHandle& operator=(const GlHandle&) = delete;
  GlHandle(GlHandle&& o) noexcept
      : context_(std::exchange(o.context_, nullptr)), id_(std::exchange(o.id_, 0)) {}
  GlHandle& operator=(GlHandle&& o) noexcept {
    if (this != &o) {
      reset();
      context_ = std::exchange(o.context_, nullptr);
      id_ = std::exchange(o.id_, 0);
    }
    return *this;
  }
  ~GlHandle() { reset(); }

  [[nodiscard]] GLuint get() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void reset() {
    if (id_ != 0 && context_ != nullptr && context_->is_current()) {
      Traits::destroy(context_->gl(), id_);
    }
    id_ = 0;
    context_ = nullptr;
  }

 private:
  const EglContext* context_ = nullptr;
  GLuint id_ = 0;
};

struct ShaderTraits {
  static void destroy(const GlFunctions& gl, GLuint id) { gl.DeleteShader(id); }
};
struct ProgramTraits {
  static void destroy(const GlFunctions& gl, GLuint id) { gl.DeleteProgram(id); }
};
struct TextureTraits {
  static void destroy(const GlFunctions& gl, GLuint id) { gl.DeleteTextures(1, &id); }
};
struct FramebufferTraits {
  static void destroy(const GlFunctions& gl, GLuint id) { gl.DeleteFramebuffers(1, &id); }
};
struct RenderbufferTraits {
  static void destroy(const GlFunctions& gl, GLuint id) { gl.DeleteRenderbuffers(1, &id); }
};
struct BufferTraits {
  static void destroy(const GlFunctions& gl, GLuint id) { gl.DeleteBuffers(1, &id); }
};
struct VertexArrayTraits {
  static void destroy(const GlFunctions& gl, GLuint id) { gl.DeleteVertexArrays(1, &id); }
};

using Shader = GlHandle<ShaderTraits>;
using Program = GlHandle<ProgramTraits>;
using Texture = GlHandle<TextureTraits>;
using Framebuffer = GlHandle<FramebufferTraits>;
using Renderbuffer = GlHandle<RenderbufferTraits>;
using Buffer = GlHandle<BufferTraits>;
using VertexArray = GlHandle<VertexArrayTraits>;

// Creation helpers; the context must be current (checked).
Texture make_texture(const EglContext& context);
Framebuffer make_framebuffer(const EglContext& context);
Renderbuffer make_renderbuffer(const EglContext& context);
Buffer make_buffer(const EglContext& context);
VertexArray make_vertex_array(const EglContext& context);

// Compiles one stage (GL_VERTEX_SHADER, GL_FRAGMENT_SHADER, GL_COMPUTE_SHADER)
// from context.glsl_header() + source; throws hullcap::Error with the
// driver's log and `name` on failure.
Shader compile_shader(const EglContext& context, GLenum stage, const std::string& source,
                      const std::string& name);
// Links the given stages; throws hullcap::Error with the log on failure.
Program link_program(const EglContext& context, std::initializer_list<const Shader*> shaders,
                     const std::string& name);

// Throws hullcap::Error naming `what` unless the bound draw framebuffer is
// complete.
void check_framebuffer(const EglContext& context, const char* what);

}  // namespace hullcap::gl
