// A headless EGL display + GL context (no window system, no surface), for the
// GPU carver and visibility. Surfaceless Mesa platform first, then the EGL
// device platform (NVIDIA, or Mesa without the surfaceless extension); where
// surfaceless renders in software but a hardware EGL device exists (NVIDIA
// next to Mesa under GLVND), the hardware device is used.
// Threading: the context is made current on the thread that creates it and
// belongs to that thread for its whole life; destroy it there too.
#pragma once

#include "runtime/core/error.hpp"
#include "runtime/gl/gl_functions.hpp"

#include <memory>
#include <string>
#include <thread>

namespace hullcap::gl {

enum class EglPlatform {
  kAuto,         // surfaceless, then device; a hardware device beats a software surfaceless one
  kSurfaceless,  // EGL_PLATFORM_SURFACELESS_MESA only
  kDevice,       // EGL_EXT_platform_device only
};

enum class GlApi {
  kAuto,     // desktop GL 4.5 core, then 4.3 core, then GLES 3.2, then GLES 3.1
  kDesktop,  // desktop GL core (4.5, else 4.3)
  kGles,     // GLES (3.2, else 3.1)
};

struct EglContextOptions {
  EglPlatform platform = EglPlatform::kAuto;
  int device = -1;           // EGL device index for the device platform; -1 = first that works
  GlApi api = GlApi::kAuto;  // which GL flavour to ask for
  bool debug = false;        // request a debug context (slower on some drivers)
  // Throws hullcap::Error naming the field when invalid.
  void check() const;
};

EglPlatform parse_egl_platform(const std::string& name);  // "auto"|"surfaceless"|"device"
GlApi parse_gl_api(const std::string& name);              // "auto"|"desktop"|"gles"
std::string to_string(EglPlatform platform);
std::string to_string(GlApi api);

// What the context turned out to be, for logs and `hullcap-egl-info`.
struct GlInfo {
  std::string platform;     // "surfaceless" or "device 0 (...)"
  std::string egl_version;  // eglQueryString(EGL_VERSION)
  std::string egl_vendor;
  std::string gl_vendor;
  std::string gl_renderer;  // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string gl_version;
  std::string glsl_version;
  bool gles = false;  // true for GLES, false for desktop GL core
  int major = 0;      // context version
  int minor = 0;
  bool compute = false;             // compute shaders + SSBOs (GL 4.3 / GLES 3.1)
  int max_texture_size = 0;         // texels
  int max_array_layers = 0;         // layers of a 2D array texture
  int max_uniform_block_size = 0;   // bytes
  int max_compute_invocations = 0;  // per work group
  int max_renderbuffer_size = 0;    // texels
};

class EglContext {
 public:
  // Opens a display, creates a context and makes it current on this thread.
  // Returns an error message (never throws for a missing or broken driver)
  // saying which platforms were tried and why each failed.
  static Expected<std::unique_ptr<EglContext>> create(const EglContextOptions& options = {});

  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;
  ~EglContext();

  [[nodiscard]] const GlFunctions& gl() const { return gl_; }
  [[nodiscard]] const GlInfo& info() const { return info_; }
  // "#version 450 core\n" or "#version 320 es\n" plus default precisions:
  // shaders are written once in the common subset and prefixed with this.
  [[nodiscard]] std::string glsl_header() const;
  // Throws ContractError unless called on the owning thread.
  void check_thread() const;
  // Makes this context current again on the owning thread (another context
  // may have been made current there since); throws Error if EGL refuses.
  void make_current() const;
  // True when this context is current on the calling thread.
  [[nodiscard]] bool is_current() const;
  [[nodiscard]] bool on_owner_thread() const { return std::this_thread::get_id() == owner_; }

 private:
  EglContext() = default;
  struct Display;
  std::shared_ptr<Display> display_;
  void* context_ = nullptr;  // EGLContext
  void* surface_ = nullptr;  // EGLSurface: a 1x1 pbuffer where surfaceless contexts are missing
  std::thread::id owner_;
  GlFunctions gl_;
  GlInfo info_;
};

}  // namespace hullcap::gl
