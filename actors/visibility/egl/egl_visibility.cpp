#include "actors/visibility/egl/egl_visibility.hpp"

#include "runtime/gl/gl_objects.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace hullcap {

namespace {

constexpr std::uint32_t kSkinBit = 0x80000000U;  // item value: (surface index + 1) | skin bit

// One instance per surface voxel: a quad on the item-buffer pixels its square
// footprint touches (integer edges, so coverage is exactly the CPU's pixel
// range), depth = camera z / far, value = its index + 1 and, where its centre
// projects (round-half-up, full resolution) onto a skin pixel, the skin bit.
const char* const kItemVertex = R"(
layout(location = 0) in uint a_voxel;
uniform ivec3 u_grid;
uniform vec3 u_c0;
uniform vec3 u_dx;
uniform vec3 u_dy;
uniform vec3 u_dz;
uniform vec4 u_k;     // fx, skew, cx, fy
uniform vec4 u_s;     // cy, width, height, has distortion
uniform vec4 u_d;     // k1, k2, p1, p2
uniform vec4 u_item;  // k3, downsample, half footprint (m), far (m)
uniform ivec2 u_buffer;
uniform int u_has_skin;
uniform usampler2D u_skin;
flat out uint v_value;
void main() {
  v_value = 0u;
  uint nx = uint(u_grid.x);
  uint ny = uint(u_grid.y);
  vec3 voxel = vec3(float(a_voxel % nx), float((a_voxel / nx) % ny), float(a_voxel / (nx * ny)));
  vec3 c = u_c0 + voxel.x * u_dx + voxel.y * u_dy + voxel.z * u_dz;
  if (c.z <= 1e-9) {
    gl_Position = vec4(-2.0, -2.0, -2.0, 1.0);  // all four corners outside: no fragments
    return;
  }
  float x = c.x / c.z;
  float y = c.y / c.z;
  if (u_s.w != 0.0) {
    float r2 = x * x + y * y;
    float radial = 1.0 + r2 * (u_d.x + r2 * (u_d.y + r2 * u_item.x));
    float xd = x * radial + 2.0 * u_d.z * x * y + u_d.w * (r2 + 2.0 * x * x);
    float yd = y * radial + u_d.z * (r2 + 2.0 * y * y) + 2.0 * u_d.w * x * y;
    x = xd;
    y = yd;
  }
  float u = u_k.x * x + u_k.y * y + u_k.z;
  float v = u_k.w * y + u_s.x;
  float ds = u_item.y;
  vec2 centre = (vec2(u, v) + 0.5) / ds - 0.5;
  vec2 radius = u_item.z * vec2(u_k.x, u_k.w) / (c.z * ds);
  vec2 lo = floor(centre - radius + 0.5);
  vec2 hi = floor(centre + radius + 0.5) + 1.0;
  vec2 size = vec2(u_buffer);
  lo = clamp(lo, vec2(-1.0), size + 1.0);
  hi = clamp(hi, vec2(-1.0), size + 1.0);
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
  vec2 window = mix(lo, hi, corner);
  gl_Position = vec4(window / size * 2.0 - 1.0, c.z / u_item.w * 2.0 - 1.0, 1.0);
  bool skin = false;
  if (u_has_skin != 0) {
    float pu = floor(u + 0.5);
    float pv = floor(v + 0.5);
    if (pu >= 0.0 && pv >= 0.0 && pu < u_s.y && pv < u_s.z) {
      skin = texelFetch(u_skin, ivec2(int(pu), int(pv)), 0).r != 0u;
    }
  }
  v_value = uint(gl_InstanceID + 1) | (skin ? 0x80000000u : 0u);
}
)";

const char* const kItemFragment = R"(
flat in uint v_value;
layout(location = 0) out uint o_value;
void main() { o_value = v_value; }
)";

void check_skin_masks(const Rig& rig, const std::vector<cv::Mat>& skin_masks) {
  if (skin_masks.empty()) return;
  if (static_cast<int>(skin_masks.size()) != rig.size()) {
    throw Error(
        fmt::format("visibility: {} skin masks for a rig of {} cameras (one per camera, or none)",
                    skin_masks.size(), rig.size()));
  }
  for (int i = 0; i < rig.size(); ++i) {
    const Camera& cam = rig.cameras[static_cast<std::size_t>(i)];
    const cv::Mat& m = skin_masks[static_cast<std::size_t>(i)];
    if (m.type() != CV_8UC1 || m.cols != cam.width || m.rows != cam.height) {
      throw Error(
          fmt::format("visibility: skin mask {} ({}) must be CV_8UC1 {}x{}, got type {} {}x{}", i,
                      cam.name, cam.width, cam.height, m.type(), m.cols, m.rows));
    }
  }
}

class EglVisibility final : public Visibility {
 public:
  EglVisibility(const VisibilityOptions& options, std::unique_ptr<gl::EglContext> context)
      : options_(options), context_(std::move(context)) {
    const gl::Shader vs =
        gl::compile_shader(*context_, GL_VERTEX_SHADER, kItemVertex, "item buffer (vertex)");
    const gl::Shader fs =
        gl::compile_shader(*context_, GL_FRAGMENT_SHADER, kItemFragment, "item buffer (fragment)");
    program_ = gl::link_program(*context_, {&vs, &fs}, "item buffer");
    const gl::GlFunctions& gl = context_->gl();
    const GLuint p = program_.get();
    gl.UseProgram(p);
    gl.Uniform1i(gl.GetUniformLocation(p, "u_skin"), 0);
    for (const char* name : {"u_grid", "u_c0", "u_dx", "u_dy", "u_dz", "u_k", "u_s", "u_d",
                             "u_item", "u_buffer", "u_has_skin"}) {
      locations_.push_back(gl.GetUniformLocation(p, name));
    }
    vertex_array_ = gl::make_vertex_array(*context_);
    voxels_ = gl::make_buffer(*context_);
    gl.BindVertexArray(vertex_array_.get());
    gl.BindBuffer(GL_ARRAY_BUFFER, voxels_.get());
    gl.EnableVertexAttribArray(0);
    gl.VertexAttribIPointer(0, 1, GL_UNSIGNED_INT, 0, nullptr);
    gl.VertexAttribDivisor(0, 1);
    skin_ = gl::make_texture(*context_);
    gl::check_gl(gl, "EGL visibility setup");
  }

  ~EglVisibility() override {
    if (context_ && context_->on_owner_thread()) {
      try {
        context_->make_current();
      } catch (const Error&) {
        // Objects go with the context below.
      }
    }
  }

  [[nodiscard]] std::string name() const override { return "egl"; }

  void compute(const Rig& rig, const Occupancy& hull, const std::vector<cv::Mat>& skin_masks,
               ReconstructionSets& out) override {
    context_->make_current();  // also checks the calling thread
    check_skin_masks(rig, skin_masks);
    const GridSpec& g = hull.spec();
    const auto ncam = static_cast<std::size_t>(rig.size());
    out.grid = g;
    out.hull = hull;
    out.surface = surface_voxels(hull);
    out.visible.clear();
    out.skin.clear();
    out.seen_by.assign(ncam, {});
    out.empty = out.surface.empty();
    if (out.empty) return;

    const gl::GlFunctions& gl = context_->gl();
    const std::size_t ns = out.surface.size();
    HULLCAP_CHECK(ns < kSkinBit - 1, "too many surface voxels for 31-bit item ids");
    gl.BindBuffer(GL_ARRAY_BUFFER, voxels_.get());
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(ns * sizeof(std::uint32_t)),
                  out.surface.data(), GL_STREAM_DRAW);
    ensure_target(rig);
    seen_.assign(ncam * ns, 0);

    const GLuint p = program_.get();
    gl.UseProgram(p);
    gl.BindVertexArray(vertex_array_.get());
    gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_.get());
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LESS);  // first drawn (lower id) wins a tie, as on the CPU
    gl.DepthMask(GL_TRUE);
    gl.Disable(GL_BLEND);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 4);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    const int ds = options_.downsample;
    const double half = 0.5 * options_.footprint_scale * g.voxel_size().norm();
    const bool with_skin = !skin_masks.empty();
    const std::array<Eigen::Vector3d, 8> corners = box_corners(g);
    for (std::size_t c = 0; c < ncam; ++c) {
      const Camera& cam = rig.cameras[c];
      const int bw = (cam.width + ds - 1) / ds, bh = (cam.height + ds - 1) / ds;
      double far = 1e-3;
      for (const Eigen::Vector3d& k : corners) far = std::max(far, cam.to_camera(k).z());
      far = far * 1.01 + 1e-3;  // every voxel centre strictly inside the depth range
      set_camera_uniforms(cam, g, ds, half, far, bw, bh, with_skin);
      if (with_skin) {
        const cv::Mat& m = skin_masks[c];
        gl.ActiveTexture(GL_TEXTURE0);
        gl.BindTexture(GL_TEXTURE_2D, skin_.get());
        if (skin_width_ != m.cols || skin_height_ != m.rows) {
          // Immutable storage: a new texture when the size changes.
          skin_ = gl::make_texture(*context_);
          gl.BindTexture(GL_TEXTURE_2D, skin_.get());
          gl.TexStorage2D(GL_TEXTURE_2D, 1, GL_R8UI, m.cols, m.rows);
          gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
          gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
          skin_width_ = m.cols;
          skin_height_ = m.rows;
        }
        gl.PixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(m.step[0]));
        gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, m.cols, m.rows, GL_RED_INTEGER, GL_UNSIGNED_BYTE,
                         m.data);
        gl.PixelStorei(GL_UNPACK_ROW_LENGTH, 0);
      }
      gl.Viewport(0, 0, bw, bh);
      const GLuint zero[] = {0, 0, 0, 0};
      const GLfloat one = 1.0F;
      gl.ClearBufferuiv(GL_COLOR, 0, zero);
      gl.ClearBufferfv(GL_DEPTH, 0, &one);
      gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(ns));
      read_items(bw, bh);
      std::uint8_t* seen = seen_.data() + c * ns;
      for (std::size_t k = 0; k < static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh);
           ++k) {
        const std::uint32_t value = items_[k * read_stride_];
        if (value == 0) continue;
        // 1 = seen, 3 = seen and on skin in this camera.
        seen[(value & ~kSkinBit) - 1] = (value & kSkinBit) != 0 ? 3 : 1;
      }
    }
    gl.Disable(GL_DEPTH_TEST);
    gl::check_gl(gl, "EGL visibility");

    for (std::size_t s = 0; s < ns; ++s) {
      bool any = false;
      bool skin = true;
      for (std::size_t c = 0; c < ncam; ++c) {
        const std::uint8_t f = seen_[c * ns + s];
        if (f == 0) continue;
        any = true;
        out.seen_by[c].push_back(out.surface[s]);
        skin = skin && f == 3;
      }
      if (!any) continue;
      out.visible.push_back(out.surface[s]);
      if (with_skin && skin) out.skin.push_back(out.surface[s]);
    }
  }

 private:
  static std::array<Eigen::Vector3d, 8> box_corners(const GridSpec& g) {
    std::array<Eigen::Vector3d, 8> out;
    for (int i = 0; i < 8; ++i) {
      out[static_cast<std::size_t>(i)] = {(i & 1) != 0 ? g.max.x() : g.min.x(),
                                          (i & 2) != 0 ? g.max.y() : g.min.y(),
                                          (i & 4) != 0 ? g.max.z() : g.min.z()};
    }
    return out;
  }

  void set_camera_uniforms(const Camera& cam, const GridSpec& g, int ds, double half, double far,
                           int bw, int bh, bool with_skin) {
    const gl::GlFunctions& gl = context_->gl();
    const Eigen::Vector3d size = g.voxel_size();
    const Eigen::Vector3d c0 = cam.to_camera(g.centre(0, 0, 0));
    const Eigen::Vector3d dx = cam.R * Eigen::Vector3d(size.x(), 0, 0);
    const Eigen::Vector3d dy = cam.R * Eigen::Vector3d(0, size.y(), 0);
    const Eigen::Vector3d dz = cam.R * Eigen::Vector3d(0, 0, size.z());
    const auto f = [](double v) { return static_cast<float>(v); };
    const GLint* l = locations_.data();
    gl.Uniform3i(l[0], g.nx, g.ny, g.nz);
    uniform3(l[1], c0);
    uniform3(l[2], dx);
    uniform3(l[3], dy);
    uniform3(l[4], dz);
    gl.Uniform4f(l[5], f(cam.K(0, 0)), f(cam.K(0, 1)), f(cam.K(0, 2)), f(cam.K(1, 1)));
    gl.Uniform4f(l[6], f(cam.K(1, 2)), f(cam.width), f(cam.height),
                 cam.has_distortion() ? 1.0F : 0.0F);
    gl.Uniform4f(l[7], f(cam.dist[0]), f(cam.dist[1]), f(cam.dist[2]), f(cam.dist[3]));
    gl.Uniform4f(l[8], f(cam.dist[4]), f(ds), f(half), f(far));
    gl.Uniform2i(l[9], bw, bh);
    gl.Uniform1i(l[10], with_skin ? 1 : 0);
  }

  void uniform3(GLint loc, const Eigen::Vector3d& v) {
    context_->gl().Uniform3f(loc, static_cast<float>(v.x()), static_cast<float>(v.y()),
                             static_cast<float>(v.z()));
  }

  void ensure_target(const Rig& rig) {
    const int ds = options_.downsample;
    int w = 1, h = 1;
    for (const Camera& c : rig.cameras) {
      w = std::max(w, (c.width + ds - 1) / ds);
      h = std::max(h, (c.height + ds - 1) / ds);
    }
    if (framebuffer_ && w == target_width_ && h == target_height_) return;
    const gl::GlInfo& info = context_->info();
    if (w > info.max_renderbuffer_size || h > info.max_renderbuffer_size) {
      throw Error(fmt::format("EGL visibility: a {}x{} item buffer exceeds the GPU's {} limit", w,
                              h, info.max_renderbuffer_size));
    }
    const gl::GlFunctions& gl = context_->gl();
    color_ = gl::make_renderbuffer(*context_);
    gl.BindRenderbuffer(GL_RENDERBUFFER, color_.get());
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_R32UI, w, h);
    depth_ = gl::make_renderbuffer(*context_);
    gl.BindRenderbuffer(GL_RENDERBUFFER, depth_.get());
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
    framebuffer_ = gl::make_framebuffer(*context_);
    gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_.get());
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_.get());
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_.get());
    const GLenum buffers[] = {GL_COLOR_ATTACHMENT0};
    gl.DrawBuffers(1, buffers);
    gl::check_framebuffer(*context_, "the item buffer");
    gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    // GLES guarantees RGBA_INTEGER reads of an integer target; RED_INTEGER
    // where the driver offers it (a quarter of the traffic).
    read_format_ = GL_RED_INTEGER;
    if (context_->info().gles) {
      GLint format = 0, type = 0;
      gl.GetIntegerv(GL_IMPLEMENTATION_COLOR_READ_FORMAT, &format);
      gl.GetIntegerv(GL_IMPLEMENTATION_COLOR_READ_TYPE, &type);
      if (format != GL_RED_INTEGER || type != GL_UNSIGNED_INT) read_format_ = GL_RGBA_INTEGER;
    }
    read_stride_ = read_format_ == GL_RED_INTEGER ? 1 : 4;
    items_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * read_stride_, 0);
    target_width_ = w;
    target_height_ = h;
    gl::check_gl(gl, "allocating the item buffer");
  }

  void read_items(int bw, int bh) {
    context_->gl().ReadPixels(0, 0, bw, bh, read_format_, GL_UNSIGNED_INT, items_.data());
  }

  VisibilityOptions options_;
  std::unique_ptr<gl::EglContext> context_;  // first: destroyed after the GL objects below
  gl::Program program_;
  std::vector<GLint> locations_;
  gl::VertexArray vertex_array_;
  gl::Buffer voxels_;
  gl::Texture skin_;
  int skin_width_ = 0;
  int skin_height_ = 0;
  gl::Renderbuffer color_;
  gl::Renderbuffer depth_;
  gl::Framebuffer framebuffer_;
  int target_width_ = 0;
  int target_height_ = 0;
  GLenum read_format_ = GL_RED_INTEGER;
  std::size_t read_stride_ = 1;
  std::vector<std::uint32_t> items_;
  std::vector<std::uint8_t> seen_;  // per camera, per surface voxel: 0, 1 seen, 3 seen on skin
};

}  // namespace

Expected<std::unique_ptr<Visibility>> create_egl_visibility(const VisibilityOptions& options) {
  return create_egl_visibility(options, gl::EglContextOptions{});
}

Expected<std::unique_ptr<Visibility>> create_egl_visibility(const VisibilityOptions& options,
                                                            const gl::EglContextOptions& context) {
  options.check();
  auto ctx = gl::EglContext::create(context);
  if (!ctx)
    return Expected<std::unique_ptr<Visibility>>::failure("visibility backend 'egl': " +
                                                          ctx.error());
  try {
    return std::unique_ptr<Visibility>(
        std::make_unique<EglVisibility>(options, std::move(ctx.value())));
  } catch (const Error& e) {
    return Expected<std::unique_ptr<Visibility>>::failure(
        std::string("visibility backend 'egl': ") + e.what());
  }
}

}  // namespace hullcap
