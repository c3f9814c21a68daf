// hullcap-egl-info: opens the headless EGL context the GPU carver would use
// and prints the platform, vendor, renderer and limits, or why it failed.
#include "runtime/gl/egl_context.hpp"

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"Print the headless EGL / OpenGL context hullcap's GPU backends would use"};
  std::string platform = "auto";
  std::string api = "auto";
  int device = -1;
  app.add_option("--platform", platform, "auto | surfaceless | device")->capture_default_str();
  app.add_option("--api", api, "auto | desktop | gles")->capture_default_str();
  app.add_option("--device", device, "EGL device index for the device platform (-1 = any)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    hullcap::gl::EglContextOptions options;
    options.platform = hullcap::gl::parse_egl_platform(platform);
    options.api = hullcap::gl::parse_gl_api(api);
    options.device = device;
    auto context = hullcap::gl::EglContext::create(options);
    if (!context) {
      fmt::print(stderr, "{}\n", context.error());
      return 1;
    }
    const hullcap::gl::GlInfo& info = (*context)->info();
    fmt::print("platform: {}\n", info.platform);
    fmt::print("egl_vendor: {}\n", info.egl_vendor);
    fmt::print("egl_version: {}\n", info.egl_version);
    fmt::print("api: {} {}.{}\n", info.gles ? "GLES" : "GL core", info.major, info.minor);
    fmt::print("vendor: {}\n", info.gl_vendor);
    fmt::print("renderer: {}\n", info.gl_renderer);
    fmt::print("version: {}\n", info.gl_version);
    fmt::print("glsl: {}\n", info.glsl_version);
    fmt::print("compute: {}\n", info.compute ? "yes" : "no");
    fmt::print("max_texture_size: {}\n", info.max_texture_size);
    fmt::print("max_array_layers: {}\n", info.max_array_layers);
    fmt::print("max_uniform_block_size: {}\n", info.max_uniform_block_size);
    fmt::print("max_compute_invocations: {}\n", info.max_compute_invocations);
  } catch (const hullcap::Error& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
