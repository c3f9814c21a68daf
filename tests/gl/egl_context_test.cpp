#include "runtime/gl/egl_context.hpp"
#include "runtime/gl/gl_objects.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <future>
#include <thread>
#include <vector>

namespace hullcap::gl {
namespace {

// Creates a context or skips the test with EGL's reason.
#define HULLCAP_CONTEXT_OR_SKIP(var, options)                                \
  auto var##_expected = EglContext::create(options);                         \
  if (!var##_expected) GTEST_SKIP() << "no EGL: " << var##_expected.error(); \
  std::unique_ptr<EglContext> var = std::move(var##_expected.value())

TEST(EglContext, CreatesACurrentContextWithInfo) {
  HULLCAP_CONTEXT_OR_SKIP(context, EglContextOptions{});
  EXPECT_TRUE(context->is_current());
  EXPECT_TRUE(context->on_owner_thread());
  const GlInfo& info = context->info();
  EXPECT_FALSE(info.platform.empty());
  EXPECT_FALSE(info.gl_renderer.empty());
  EXPECT_NE(info.gl_renderer, "?");
  EXPECT_GE(info.major, 3);
  EXPECT_GE(info.max_texture_size, 2048);
  EXPECT_NO_THROW(check_gl(context->gl(), "nothing"));
}

TEST(EglContext, DevicePlatformIndexOutOfRangeIsAnErrorValue) {
  EglContextOptions options;
  options.platform = EglPlatform::kDevice;
  options.device = 999;
  auto context = EglContext::create(options);
  ASSERT_FALSE(context.ok());
  EXPECT_NE(context.error().find("999"), std::string::npos) << context.error();
  EXPECT_NE(context.error().find("EGL unavailable"), std::string::npos) << context.error();
}

TEST(EglContext, InvalidOptionsAreAnErrorValue) {
  EglContextOptions options;
  options.device = -7;
  auto context = EglContext::create(options);
  ASSERT_FALSE(context.ok());
  EXPECT_NE(context.error().find("device"), std::string::npos) << context.error();
}

TEST(EglContext, ParsesNames) {
  EXPECT_EQ(parse_egl_platform("surfaceless"), EglPlatform::kSurfaceless);
  EXPECT_EQ(parse_egl_platform("device"), EglPlatform::kDevice);
  EXPECT_EQ(parse_gl_api("gles"), GlApi::kGles);
  EXPECT_THROW(parse_egl_platform("x11"), Error);
  EXPECT_THROW(parse_gl_api("vulkan"), Error);
  EXPECT_EQ(to_string(EglPlatform::kDevice), "device");
}

TEST(EglContext, EachPlatformAndApiWhereOffered) {
  // Every combination either works or says why; none crashes. At least one
  // must work where the default works.
  HULLCAP_CONTEXT_OR_SKIP(reference, EglContextOptions{});
  reference.reset();
  int working = 0;
  for (EglPlatform p : {EglPlatform::kSurfaceless, EglPlatform::kDevice}) {
    for (GlApi a : {GlApi::kDesktop, GlApi::kGles}) {
      EglContextOptions options;
      options.platform = p;
      options.api = a;
      auto context = EglContext::create(options);
      if (!context) {
        EXPECT_FALSE(context.error().empty());
        continue;
      }
      ++working;
      EXPECT_EQ((*context)->info().gles, a == GlApi::kGles);
      const std::string header = (*context)->glsl_header();
      EXPECT_NE(header.find(a == GlApi::kGles ? " es" : " core"), std::string::npos) << header;
    }
  }
  EXPECT_GE(working, 1);
}

TEST(EglContext, CheckThreadRejectsOtherThreads) {
  HULLCAP_CONTEXT_OR_SKIP(context, EglContextOptions{});
  EXPECT_NO_THROW(context->check_thread());
  auto other = std::async(std::launch::async, [&] {
    bool threw = false;
    try {
      context->make_current();
    } catch (const ContractError&) {
      threw = true;
    }
    return std::make_pair(threw, context->is_current());
  });
  const auto [threw, current_there] = other.get();
  EXPECT_TRUE(threw);
  EXPECT_FALSE(current_there);
  EXPECT_TRUE(context->is_current());
}

TEST(EglContext, TwoContextsOnOneThreadSwitch) {
  HULLCAP_CONTEXT_OR_SKIP(a, EglContextOptions{});
  HULLCAP_CONTEXT_OR_SKIP(b, EglContextOptions{});
  EXPECT_TRUE(b->is_current());
  EXPECT_FALSE(a->is_current());
  a->make_current();
  EXPECT_TRUE(a->is_current());
  b.reset();  // destroying a non-current context leaves the current one alone
  EXPECT_TRUE(a->is_current());
  EXPECT_NO_THROW(check_gl(a->gl(), "after destroying another context"));
}

TEST(EglContext, ContextsOnSeparateThreadsAreIndependent) {
  HULLCAP_CONTEXT_OR_SKIP(main_context, EglContextOptions{});
  auto other = std::async(std::launch::async, [] {
    auto context = EglContext::create();
    if (!context) return std::string("error: ") + context.error();
    return (*context)->is_current() ? std::string("ok") : std::string("not current");
  });
  EXPECT_EQ(other.get(), "ok");
  EXPECT_TRUE(main_context->is_current());
  EXPECT_NO_THROW(check_gl(main_context->gl(), "after another thread's context"));
}

TEST(GlObjects, ComputeShaderWritesABufferThatReadsBack) {
  HULLCAP_CONTEXT_OR_SKIP(context, EglContextOptions{});
  if (!context->info().compute)
    GTEST_SKIP() << "no compute shaders on " << context->info().gl_version;
  const GlFunctions& gl = context->gl();
  const Shader cs = compile_shader(*context, GL_COMPUTE_SHADER, R"(
layout(local_size_x = 32) in;
layout(std430, binding = 0) buffer Out { uint v[]; };
void main() { v[gl_GlobalInvocationID.x] = gl_GlobalInvocationID.x * 3u + 1u; }
)",
                                   "test compute");
  const Program program = link_program(*context, {&cs}, "test compute");
  Buffer buffer = make_buffer(*context);
  constexpr int kN = 256;
  gl.BindBuffer(GL_SHADER_STORAGE_BUFFER, buffer.get());
  gl.BufferData(GL_SHADER_STORAGE_BUFFER, kN * 4, nullptr, GL_DYNAMIC_READ);
  gl.BindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, buffer.get());
  gl.UseProgram(program.get());
  gl.DispatchCompute(kN / 32, 1, 1);
  gl.MemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  const void* p = gl.MapBufferRange(GL_SHADER_STORAGE_BUFFER, 0, kN * 4, GL_MAP_READ_BIT);
  ASSERT_NE(p, nullptr);
  std::vector<std::uint32_t> v(kN);
  std::memcpy(v.data(), p, kN * 4);
  gl.UnmapBuffer(GL_SHADER_STORAGE_BUFFER);
  for (int i = 0; i < kN; ++i) ASSERT_EQ(v[static_cast<std::size_t>(i)], std::uint32_t(i * 3 + 1));
  EXPECT_NO_THROW(check_gl(gl, "compute round trip"));
}

TEST(GlObjects, FramebufferRendersAndReadsBack) {
  HULLCAP_CONTEXT_OR_SKIP(context, EglContextOptions{});
  const GlFunctions& gl = context->gl();
  const Shader vs = compile_shader(*context, GL_VERTEX_SHADER, R"(
void main() {
  vec2 c = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
  gl_Position = vec4(c * 2.0 - 1.0, 0.0, 1.0);
}
)",
                                   "test vertex");
  const Shader fs = compile_shader(*context, GL_FRAGMENT_SHADER, R"(
layout(location = 0) out vec4 o;
void main() { o = vec4(mod(floor(gl_FragCoord.x), 2.0), 0.0, 0.0, 1.0); }
)",
                                   "test fragment");
  const Program program = link_program(*context, {&vs, &fs}, "test draw");
  Texture target = make_texture(*context);
  gl.BindTexture(GL_TEXTURE_2D, target.get());
  gl.TexStorage2D(GL_TEXTURE_2D, 1, GL_R8, 16, 4);
  Framebuffer fb = make_framebuffer(*context);
  gl.BindFramebuffer(GL_FRAMEBUFFER, fb.get());
  gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target.get(), 0);
  check_framebuffer(*context, "test");
  VertexArray vao = make_vertex_array(*context);
  gl.BindVertexArray(vao.get());
  gl.Viewport(0, 0, 16, 4);
  gl.UseProgram(program.get());
  gl.DrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  std::vector<std::uint8_t> pixels(16 * 4, 7);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, 16, 4, GL_RED, GL_UNSIGNED_BYTE, pixels.data());
  for (int i = 0; i < 64; ++i) EXPECT_EQ(pixels[static_cast<std::size_t>(i)], (i % 2) * 255) << i;
  EXPECT_NO_THROW(check_gl(gl, "draw round trip"));
}

TEST(GlObjects, ShaderCompileErrorCarriesTheLog) {
  HULLCAP_CONTEXT_OR_SKIP(context, EglContextOptions{});
  try {
    (void)compile_shader(*context, GL_FRAGMENT_SHADER, "void main() { undefined_thing(); }",
                         "broken shader");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken shader"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("undefined_thing"), std::string::npos) << e.what();
  }
}

TEST(GlObjects, CheckGlNamesTheError) {
  HULLCAP_CONTEXT_OR_SKIP(context, EglContextOptions{});
  context->gl().Enable(0xFFFF);  // not a capability: GL_INVALID_ENUM
  try {
    check_gl(context->gl(), "a bad glEnable");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("GL_INVALID_ENUM"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a bad glEnable"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(check_gl(context->gl(), "drained"));
}

TEST(GlObjects, HandlesMoveAndFreeOnlyWhileCurrent) {
  HULLCAP_CONTEXT_OR_SKIP(a, EglContextOptions{});
  Texture t = make_texture(*a);
  const GLuint id = t.get();
  ASSERT_NE(id, 0U);
  Texture moved = std::move(t);
  EXPECT_EQ(moved.get(), id);
  EXPECT_EQ(t.get(), 0U);  // NOLINT(bugprone-use-after-move): moved-from state is specified
  {
    HULLCAP_CONTEXT_OR_SKIP(b, EglContextOptions{});
    Texture in_b = make_texture(*b);
    a->make_current();
    // in_b's context is not current: its destructor must not delete the
    // same-numbered object of context a.
  }
  a->make_current();
  const GlFunctions& gl = a->gl();
  gl.BindTexture(GL_TEXTURE_2D, moved.get());
  EXPECT_NO_THROW(check_gl(gl, "binding a live texture"));
  moved.reset();
  EXPECT_FALSE(moved);
}

}  // namespace
}  // namespace hullcap::gl
