#include "runtime/gl/egl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <spdlog/spdlog.h>

#include <fmt/format.h>

#include <map>
#include <mutex>
#include <sstream>
#include <vector>

namespace hullcap::gl {

namespace {

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  std::istringstream words(list);
  std::string w;
  while (words >> w) {
    if (w == name) return true;
  }
  return false;
}

const char* egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST:
      return "EGL_CONTEXT_LOST";
    default:
      return "unknown EGL error";
  }
}

std::string egl_error() {
  const EGLint e = eglGetError();
  return fmt::format("{} (0x{:04x})", egl_error_name(e), e);
}

// eglInitialize is not reference counted and eglTerminate tears a display
// down for every user in the process (EGL returns the same handle for the
// same platform and device), so displays are counted here.
std::mutex& display_mutex() {
  static std::mutex m;
  return m;
}
std::map<EGLDisplay, int>& display_refs() {
  static std::map<EGLDisplay, int> refs;
  return refs;
}

bool is_software_renderer(const std::string& renderer) {
  for (const char* name : {"llvmpipe", "softpipe", "swrast", "SWR", "lavapipe"}) {
    if (renderer.find(name) != std::string::npos) return true;
  }
  return false;
}

struct ApiChoice {
  bool gles;
  int major;
  int minor;
};

std::vector<ApiChoice> api_choices(GlApi api) {
  std::vector<ApiChoice> out;
  if (api != GlApi::kGles) {
    out.push_back({false, 4, 5});
    out.push_back({false, 4, 3});
  }
  if (api != GlApi::kDesktop) {
    out.push_back({true, 3, 2});
    out.push_back({true, 3, 1});
  }
  return out;
}

std::string gl_string(const GlFunctions& gl, GLenum name) {
  const GLubyte* s = gl.GetString(name);
  return s == nullptr ? std::string("?") : std::string(reinterpret_cast<const char*>(s));
}

int gl_int(const GlFunctions& gl, GLenum name) {
  GLint v = 0;
  gl.GetIntegerv(name, &v);
  return v;
}

}  // namespace

struct EglContext::Display {
  EGLDisplay handle = EGL_NO_DISPLAY;
  std::string label;
  Display(EGLDisplay h, std::string l) : handle(h), label(std::move(l)) {}
  Display(const Display&) = delete;
  Display& operator=(const Display&) = delete;
  ~Display() {
    const std::lock_guard<std::mutex> lock(display_mutex());
    auto it = display_refs().find(handle);
    if (it != display_refs().end() && --it->second == 0) {
      display_refs().erase(it);
      eglTerminate(handle);
    }
  }
  // Initialises (or re-uses) the display; nullptr with a reason on failure.
  static std::shared_ptr<Display> open(EGLDisplay handle, const std::string& label,
                                       std::string* why) {
    if (handle == EGL_NO_DISPLAY) {
      *why = fmt::format("{}: no display ({})", label, egl_error());
      return nullptr;
    }
    const std::lock_guard<std::mutex> lock(display_mutex());
    int& refs = display_refs()[handle];
    if (refs == 0) {
      EGLint major = 0, minor = 0;
      if (eglInitialize(handle, &major, &minor) != EGL_TRUE) {
        *why = fmt::format("{}: eglInitialize failed ({})", label, egl_error());
        display_refs().erase(handle);
        return nullptr;
      }
    }
    ++refs;
    return std::make_shared<Display>(handle, label);
  }
};

void EglContextOptions::check() const {
  if (device < -1) {
    throw Error(
        fmt::format("EGL options: 'device' must be -1 (any) or a device index, got {}", device));
  }
}

EglPlatform parse_egl_platform(const std::string& name) {
  if (name == "auto") return EglPlatform::kAuto;
  if (name == "surfaceless") return EglPlatform::kSurfaceless;
  if (name == "device") return EglPlatform::kDevice;
  throw Error(fmt::format("EGL platform '{}': expected auto, surfaceless or device", name));
}

GlApi parse_gl_api(const std::string& name) {
  if (name == "auto") return GlApi::kAuto;
  if (name == "desktop" || name == "gl") return GlApi::kDesktop;
  if (name == "gles") return GlApi::kGles;
  throw Error(fmt::format("GL API '{}': expected auto, desktop or gles", name));
}

std::string to_string(EglPlatform platform) {
  switch (platform) {
    case EglPlatform::kAuto:
      return "auto";
    case EglPlatform::kSurfaceless:
      return "surfaceless";
    case EglPlatform::kDevice:
      return "device";
  }
  return "?";
}

std::string to_string(GlApi api) {
  switch (api) {
    case GlApi::kAuto:
      return "auto";
    case GlApi::kDesktop:
      return "desktop";
    case GlApi::kGles:
      return "gles";
  }
  return "?";
}

Expected<std::unique_ptr<EglContext>> EglContext::create(const EglContextOptions& options) {
  try {
    options.check();
  } catch (const Error& e) {
    return Expected<std::unique_ptr<EglContext>>::failure(e.what());
  }
  std::vector<std::string> failures;
  // Candidate displays: surfaceless first, then the EGL devices.
  struct Candidate {
    std::string label;
    EGLDisplay handle;
    bool software;  // an EGL device that says it is a software renderer
  };
  std::vector<Candidate> candidates;
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client_ext == nullptr) eglGetError();  // EGL 1.4 without client extensions: not an error

  if (options.platform != EglPlatform::kDevice) {
    if (has_extension(client_ext, "EGL_MESA_platform_surfaceless")) {
      candidates.push_back(
          {"surfaceless",
           eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
           false});
    } else {
      failures.emplace_back("surfaceless: EGL_MESA_platform_surfaceless not offered");
    }
  }
  if (options.platform != EglPlatform::kSurfaceless) {
    const bool enumerate = has_extension(client_ext, "EGL_EXT_device_enumeration") ||
                           has_extension(client_ext, "EGL_EXT_device_base");
    const bool platform = has_extension(client_ext, "EGL_EXT_platform_device");
    auto query_devices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        eglGetProcAddress("eglQueryDeviceStringEXT"));
    if (!enumerate || !platform || query_devices == nullptr) {
      failures.emplace_back(
          "device: EGL_EXT_device_enumeration / EGL_EXT_platform_device not offered");
    } else {
      EGLint n = 0;
      std::vector<EGLDeviceEXT> devices(16);
      if (query_devices(static_cast<EGLint>(devices.size()), devices.data(), &n) != EGL_TRUE) {
        failures.push_back(fmt::format("device: eglQueryDevicesEXT failed ({})", egl_error()));
        n = 0;
      }
      devices.resize(static_cast<std::size_t>(n));
      if (options.device >= n) {
        failures.push_back(fmt::format("device: index {} out of range ({} EGL device{} found)",
                                       options.device, n, n == 1 ? "" : "s"));
      } else if (n == 0) {
        failures.emplace_back("device: no EGL devices found");
      }
      for (int i = 0; i < n; ++i) {
        if (options.device >= 0 && i != options.device) continue;
        EGLDeviceEXT dev = devices[static_cast<std::size_t>(i)];
        std::string what;
        bool software = false;
        if (query_string != nullptr) {
          const char* dev_ext = query_string(dev, EGL_EXTENSIONS);
          if (has_extension(dev_ext, "EGL_EXT_device_drm")) {
            const char* file = query_string(dev, EGL_DRM_DEVICE_FILE_EXT);
            if (file != nullptr) what = file;
          }
          software = has_extension(dev_ext, "EGL_MESA_device_software");
          if (what.empty() && software) what = "software";
          eglGetError();
        }
        candidates.push_back(
            {what.empty() ? fmt::format("device {}", i) : fmt::format("device {} ({})", i, what),
             eglGetPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, dev, nullptr), software});
      }
    }
  }

  // Opens one candidate: a current context, or nullptr with its reasons added.
  auto open_candidate = [&](const Candidate& candidate) -> std::unique_ptr<EglContext> {
    const std::string& label = candidate.label;
    const EGLDisplay handle = candidate.handle;
    std::string why;
    std::shared_ptr<Display> display = Display::open(handle, label, &why);
    if (display == nullptr) {
      failures.push_back(why);
      return nullptr;
    }
    const char* dpy_ext = eglQueryString(handle, EGL_EXTENSIONS);
    const bool no_config = has_extension(dpy_ext, "EGL_KHR_no_config_context") ||
                           has_extension(dpy_ext, "EGL_MESA_configless_context");
    const bool surfaceless = has_extension(dpy_ext, "EGL_KHR_surfaceless_context");
    for (const ApiChoice& api : api_choices(options.api)) {
      const std::string flavour =
          fmt::format("{} {}.{}", api.gles ? "GLES" : "GL core", api.major, api.minor);
      if (eglBindAPI(api.gles ? EGL_OPENGL_ES_API : EGL_OPENGL_API) != EGL_TRUE) {
        failures.push_back(fmt::format("{}: {} not supported ({})", label, flavour, egl_error()));
        continue;
      }
      EGLConfig config = EGL_NO_CONFIG_KHR;
      if (!no_config || !surfaceless) {
        const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE,
                                         api.gles ? EGL_OPENGL_ES3_BIT : EGL_OPENGL_BIT,
                                         EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
        EGLint count = 0;
        if (eglChooseConfig(handle, config_attribs, &config, 1, &count) != EGL_TRUE || count < 1) {
          failures.push_back(fmt::format("{}: no EGL config for {}", label, flavour));
          continue;
        }
      }
      std::vector<EGLint> attribs = {EGL_CONTEXT_MAJOR_VERSION, api.major,
                                     EGL_CONTEXT_MINOR_VERSION, api.minor};
      if (!api.gles) {
        attribs.insert(attribs.end(),
                       {EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT});
      }
      if (options.debug) attribs.insert(attribs.end(), {EGL_CONTEXT_OPENGL_DEBUG, EGL_TRUE});
      attribs.push_back(EGL_NONE);
      EGLContext ctx = eglCreateContext(handle, config, EGL_NO_CONTEXT, attribs.data());
      if (ctx == EGL_NO_CONTEXT) {
        failures.push_back(
            fmt::format("{}: cannot create a {} context ({})", label, flavour, egl_error()));
        continue;
      }
      EGLSurface surface = EGL_NO_SURFACE;
      if (!surfaceless) {
        // Drivers without surfaceless contexts still need something to be
        // current with; all rendering goes to our own framebuffers.
        const EGLint pbuffer_attribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
        surface = eglCreatePbufferSurface(handle, config, pbuffer_attribs);
        if (surface == EGL_NO_SURFACE) {
          failures.push_back(fmt::format("{}: cannot create a pbuffer ({})", label, egl_error()));
          eglDestroyContext(handle, ctx);
          continue;
        }
      }
      if (eglMakeCurrent(handle, surface, surface, ctx) != EGL_TRUE) {
        failures.push_back(fmt::format("{}: cannot make the {} context current ({})", label,
                                       flavour, egl_error()));
        if (surface != EGL_NO_SURFACE) eglDestroySurface(handle, surface);
        eglDestroyContext(handle, ctx);
        continue;
      }
      std::unique_ptr<EglContext> out(new EglContext());
      out->display_ = display;
      out->context_ = ctx;
      out->surface_ = surface;
      out->owner_ = std::this_thread::get_id();
      std::string missing;
      if (!load_gl_functions(out->gl_, &missing)) {
        failures.push_back(fmt::format("{}: {} entry point {} missing", label, flavour, missing));
        continue;  // out's destructor releases the context
      }
      GlInfo& info = out->info_;
      const GlFunctions& gl = out->gl_;
      info.platform = label;
      const char* egl_version = eglQueryString(handle, EGL_VERSION);
      const char* egl_vendor = eglQueryString(handle, EGL_VENDOR);
      info.egl_version = egl_version != nullptr ? egl_version : "?";
      info.egl_vendor = egl_vendor != nullptr ? egl_vendor : "?";
      info.gl_vendor = gl_string(gl, GL_VENDOR);
      info.gl_renderer = gl_string(gl, GL_RENDERER);
      info.gl_version = gl_string(gl, GL_VERSION);
      info.glsl_version = gl_string(gl, GL_SHADING_LANGUAGE_VERSION);
      info.gles = api.gles;
      info.major = gl_int(gl, GL_MAJOR_VERSION);
      info.minor = gl_int(gl, GL_MINOR_VERSION);
      info.compute = api.gles ? (info.major > 3 || (info.major == 3 && info.minor >= 1))
                              : (info.major > 4 || (info.major == 4 && info.minor >= 3));
      info.max_texture_size = gl_int(gl, GL_MAX_TEXTURE_SIZE);
      info.max_array_layers = gl_int(gl, GL_MAX_ARRAY_TEXTURE_LAYERS);
      info.max_uniform_block_size = gl_int(gl, GL_MAX_UNIFORM_BLOCK_SIZE);
      info.max_renderbuffer_size = gl_int(gl, GL_MAX_RENDERBUFFER_SIZE);
      if (info.compute)
        info.max_compute_invocations = gl_int(gl, GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS);
      try {
        check_gl(gl, "context creation");
      } catch (const Error& e) {
        failures.push_back(fmt::format("{}: {}", label, e.what()));
        continue;
      }
      spdlog::debug("EGL: {} | {} | {} | {}", info.platform, info.gl_vendor, info.gl_renderer,
                    info.gl_version);
      return out;
    }
    return nullptr;
  };

  // Surfaceless first. But with GLVND a machine with an NVIDIA GPU and Mesa
  // installed offers Mesa's surfaceless platform too, which there renders in
  // software: when surfaceless gives a software renderer and a hardware EGL
  // device exists, the hardware device wins.
  std::unique_ptr<EglContext> software;
  for (const Candidate& c : candidates) {
    if (c.software) continue;
    std::unique_ptr<EglContext> context = open_candidate(c);
    if (context == nullptr) continue;
    if (!is_software_renderer(context->info().gl_renderer)) return context;
    if (software == nullptr) software = std::move(context);
  }
  if (software != nullptr) {
    if (!software->is_current()) {
      try {
        software->make_current();
      } catch (const Error& e) {
        failures.emplace_back(e.what());
        software.reset();
      }
    }
    if (software != nullptr) return software;
  }
  for (const Candidate& c : candidates) {
    if (!c.software) continue;
    if (std::unique_ptr<EglContext> context = open_candidate(c)) return context;
  }
  std::string message = "EGL unavailable";
  for (std::size_t i = 0; i < failures.size(); ++i) {
    message += (i == 0 ? ": " : "; ") + failures[i];
  }
  return Expected<std::unique_ptr<EglContext>>::failure(message);
}

EglContext::~EglContext() {
  if (display_ == nullptr) return;
  const EGLDisplay d = display_->handle;
  if (eglGetCurrentContext() == context_) {
    eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
  // A context still current on another thread is freed by EGL once released.
  if (surface_ != nullptr) eglDestroySurface(d, surface_);
  if (context_ != nullptr) eglDestroyContext(d, context_);
}

void EglContext::make_current() const {
  check_thread();
  if (eglGetCurrentContext() == context_) return;
  if (eglMakeCurrent(display_->handle, surface_, surface_, context_) != EGL_TRUE) {
    throw Error(fmt::format("EGL: cannot make the context current again ({})", egl_error()));
  }
}

bool EglContext::is_current() const { return eglGetCurrentContext() == context_; }

void EglContext::check_thread() const {
  HULLCAP_CHECK(
      std::this_thread::get_id() == owner_,
      "the GL context belongs to the thread that created it; use it from that thread only");
}

std::string EglContext::glsl_header() const {
  if (info_.gles) {
    return fmt::format(
        "#version {}{}0 es\nprecision highp float;\nprecision highp int;\n"
        "precision highp usampler2DArray;\nprecision highp usampler2D;\n",
        info_.major, info_.minor);
  }
  return fmt::format("#version {}{}0 core\n", info_.major, info_.minor);
}

}  // namespace hullcap::gl
