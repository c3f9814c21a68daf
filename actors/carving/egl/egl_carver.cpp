#include "actors/carving/egl/egl_carver.hpp"

#include "runtime/gl/gl_objects.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>

namespace hullcap {

namespace {

static_assert(std::endian::native == std::endian::little,
              "packed GPU words are copied into Occupancy words as little-endian");

constexpr int kMaxCameras = 64;     // cameras in the uniform block (8 KiB of 16 KiB minimum)
constexpr int kVec4PerCamera = 8;   // layout of one camera in the block, see camera_block()
constexpr int kComputeGroup = 64;   // compute work-group size (invocations)
constexpr int kMaxGroupsX = 65535;  // GL's guaranteed minimum work-group count per axis

// Per camera, in camera coordinates: the centre of voxel (0,0,0) and the
// steps per voxel along x, y, z (computed in double, so the GPU only adds
// small float terms); then intrinsics, image size and distortion.
void camera_block(const Camera& cam, const GridSpec& grid, float* out) {
  const Eigen::Vector3d size = grid.voxel_size();
  const Eigen::Vector3d c0 = cam.to_camera(grid.centre(0, 0, 0));
  const Eigen::Vector3d dx = cam.R * Eigen::Vector3d(size.x(), 0, 0);
  const Eigen::Vector3d dy = cam.R * Eigen::Vector3d(0, size.y(), 0);
  const Eigen::Vector3d dz = cam.R * Eigen::Vector3d(0, 0, size.z());
  const std::array<double, 32> v = {c0.x(),
                                    c0.y(),
                                    c0.z(),
                                    0.0,  //
                                    dx.x(),
                                    dx.y(),
                                    dx.z(),
                                    0.0,  //
                                    dy.x(),
                                    dy.y(),
                                    dy.z(),
                                    0.0,  //
                                    dz.x(),
                                    dz.y(),
                                    dz.z(),
                                    0.0,  //
                                    cam.K(0, 0),
                                    cam.K(0, 1),
                                    cam.K(0, 2),
                                    cam.K(1, 1),  //
                                    cam.K(1, 2),
                                    double(cam.width),
                                    double(cam.height),
                                    cam.has_distortion() ? 1.0 : 0.0,
                                    cam.dist[0],
                                    cam.dist[1],
                                    cam.dist[2],
                                    cam.dist[3],  //
                                    cam.dist[4],
                                    0.0,
                                    0.0,
                                    0.0};
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = static_cast<float>(v[i]);
}

// The contract's pixel test in GLSL: projection with distortion, round-half-up,
// outside the image or behind the camera = carved.
const char* const kProjectGlsl = R"(
#define MAX_CAMERAS 64
layout(std140) uniform Cameras { vec4 cam[MAX_CAMERAS * 8]; };
uniform usampler2DArray u_masks;
uniform ivec3 u_grid;

bool in_mask(int i, ivec3 voxel) {
  int b = i * 8;
  vec3 v = vec3(voxel);
  vec3 c = cam[b].xyz + v.x * cam[b + 1].xyz + v.y * cam[b + 2].xyz + v.z * cam[b + 3].xyz;
  if (c.z <= 1e-9) return false;
  float x = c.x / c.z;
  float y = c.y / c.z;
  vec4 k = cam[b + 4];
  vec4 s = cam[b + 5];
  if (s.w != 0.0) {
    vec4 d = cam[b + 6];
    float k3 = cam[b + 7].x;
    float r2 = x * x + y * y;
    float radial = 1.0 + r2 * (d.x + r2 * (d.y + r2 * k3));
    float xd = x * radial + 2.0 * d.z * x * y + d.w * (r2 + 2.0 * x * x);
    float yd = y * radial + d.z * (r2 + 2.0 * y * y) + 2.0 * d.w * x * y;
    x = xd;
    y = yd;
  }
  float pu = floor(k.x * x + k.y * y + k.z + 0.5);
  float pv = floor(k.w * y + s.x + 0.5);
  // Written so that NaN and infinities fail the test (carved).
  if (!(pu >= 0.0 && pv >= 0.0 && pu < s.y && pv < s.z)) return false;
  return texelFetch(u_masks, ivec3(int(pu), int(pv), i), 0).r != 0u;
}
)";

// One instance per tile (= z-slice); tile t of the pass covers framebuffer
// texels [tx*nx, (tx+1)*nx) x [ty*ny, (ty+1)*ny): edges on texel boundaries,
// so every texel centre is one voxel centre, rasterised exactly once.
const char* const kSliceVertex = R"(
uniform ivec3 u_grid;
uniform ivec2 u_layout;  // tile columns, framebuffer rows in texels
uniform ivec2 u_fb;      // framebuffer size in texels
uniform int u_z0;        // first slice of this pass
flat out int v_slice;
void main() {
  int t = gl_InstanceID;
  int tx = t % u_layout.x;
  int ty = t / u_layout.x;
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
  vec2 texel = (vec2(float(tx), float(ty)) + corner) * vec2(u_grid.xy);
  gl_Position = vec4(texel / vec2(u_fb) * 2.0 - 1.0, 0.0, 1.0);
  v_slice = u_z0 + t;
}
)";

const char* const kSliceFragment = R"(
uniform ivec2 u_layout;
uniform int u_z0;
uniform int u_cameras;
uniform int u_camera;  // blend method: the camera of this draw
flat in int v_slice;
layout(location = 0) out vec4 o_inside;
void main() {
  int t = v_slice - u_z0;
  ivec2 texel = ivec2(gl_FragCoord.xy);
  ivec3 voxel = ivec3(texel.x - (t % u_layout.x) * u_grid.x, texel.y - (t / u_layout.x) * u_grid.y,
                      v_slice);
#ifdef BLEND
  bool inside = in_mask(u_camera, voxel);
#else
  bool inside = true;
  for (int i = 0; i < u_cameras && inside; ++i) inside = in_mask(i, voxel);
#endif
  o_inside = vec4(inside ? 1.0 : 0.0);
}
)";

const char* const kCompute = R"(
layout(local_size_x = 64) in;
layout(std430, binding = 0) writeonly buffer Words { uint words[]; };
uniform int u_cameras;
uniform uint u_words;     // 32-bit words in the grid
uniform uint u_count;     // voxels in the grid
uniform uint u_row;       // invocations per row of the dispatch
void main() {
  uint w = gl_GlobalInvocationID.y * u_row + gl_GlobalInvocationID.x;
  if (w >= u_words) return;
  uint first = w * 32u;
  uint nx = uint(u_grid.x);
  uint ny = uint(u_grid.y);
  ivec3 v = ivec3(int(first % nx), int((first / nx) % ny), int(first / (nx * ny)));
  uint n = min(32u, u_count - first);
  uint bits = 0u;
  for (uint b = 0u; b < n; ++b) {
    bool inside = true;
    for (int i = 0; i < u_cameras && inside; ++i) inside = in_mask(i, v);
    if (inside) bits |= 1u << b;
    v.x += 1;
    if (v.x == u_grid.x) {
      v.x = 0;
      v.y += 1;
      if (v.y == u_grid.y) {
        v.y = 0;
        v.z += 1;
      }
    }
  }
  words[w] = bits;
}
)";

// Sets bits of `words` from one row of bytes (0 or 255) starting at linear
// voxel index `first`.
void pack_row(const std::uint8_t* row, int n, std::uint64_t first, std::uint64_t* words) {
  int x = 0;
  // Aligned runs of 8 bytes -> 8 bits with one multiply (the top bit of each
  // byte gathered into the top byte).
  if ((first & 7U) == 0) {
    for (; x + 8 <= n; x += 8) {
      std::uint64_t v;
      std::memcpy(&v, row + x, 8);
      const std::uint64_t bits = ((v & 0x8080808080808080ULL) * 0x0002040810204081ULL) >> 56;
      const std::uint64_t i = first + static_cast<std::uint64_t>(x);
      words[i >> 6] |= bits << (i & 63U);
    }
  }
  for (; x < n; ++x) {
    const std::uint64_t i = first + static_cast<std::uint64_t>(x);
    words[i >> 6] |= static_cast<std::uint64_t>(row[x] != 0) << (i & 63U);
  }
}

class EglCarver final : public Carver {
 public:
  EglCarver(const CarveOptions& options, const EglCarverOptions& egl,
            std::unique_ptr<gl::EglContext> context)
      : options_(options), egl_(egl), context_(std::move(context)) {
    const gl::GlInfo& info = context_->info();
    method_ = egl.method;
    if (method_ == EglCarveMethod::kAuto) {
      method_ = info.compute ? EglCarveMethod::kCompute : EglCarveMethod::kSinglePass;
    }
    if (method_ == EglCarveMethod::kCompute && !info.compute) {
      throw Error(fmt::format("EGL carver: method 'compute' needs GL 4.3 or GLES 3.1, have {}",
                              info.gl_version));
    }
    const GridSpec& g = options_.grid;
    const int limit = std::min({info.max_texture_size, info.max_renderbuffer_size,
                                std::max(egl.max_framebuffer_size, std::max(g.nx, g.ny))});
    if (method_ != EglCarveMethod::kCompute && (g.nx > limit || g.ny > limit)) {
      throw Error(fmt::format("EGL carver: a {}x{} slice exceeds the GPU's {} texel limit", g.nx,
                              g.ny, limit));
    }
    build_programs();
    if (method_ != EglCarveMethod::kCompute) setup_slices(limit);
    camera_data_.assign(static_cast<std::size_t>(kMaxCameras * kVec4PerCamera * 4), 0.0F);
    camera_buffer_ = gl::make_buffer(*context_);
    const gl::GlFunctions& gl = context_->gl();
    gl.BindBuffer(GL_UNIFORM_BUFFER, camera_buffer_.get());
    gl.BufferData(GL_UNIFORM_BUFFER, static_cast<GLsizeiptr>(camera_data_.size() * sizeof(float)),
                  nullptr, GL_DYNAMIC_DRAW);
    gl.BindBufferBase(GL_UNIFORM_BUFFER, 0, camera_buffer_.get());
    vertex_array_ = gl::make_vertex_array(*context_);
    gl::check_gl(gl, "EGL carver setup");
    spdlog::debug("EGL carver: {} on {} ({}, {})", to_string(method_), info.gl_renderer,
                  info.gl_version, info.platform);
  }

  ~EglCarver() override {
    // GL objects are deleted only while the context is current here; members
    // are destroyed after this body, before context_ (declared first).
    if (context_ && context_->on_owner_thread()) {
      try {
        context_->make_current();
      } catch (const Error&) {
        // The context is torn down with its objects below anyway.
      }
    }
  }

  void carve(const Rig& rig, const std::vector<cv::Mat>& masks, Occupancy& out) override {
    context_->make_current();  // also checks the calling thread
    check_carve_inputs(rig, masks);
    if (rig.size() > kMaxCameras) {
      throw Error(
          fmt::format("EGL carver: {} cameras, at most {} supported", rig.size(), kMaxCameras));
    }
    const gl::GlFunctions& gl = context_->gl();
    upload_masks(rig, masks);
    upload_cameras(rig);
    out.reset(options_.grid);
    if (method_ == EglCarveMethod::kCompute) {
      carve_compute(rig, out);
    } else {
      carve_slices(rig, out);
    }
    gl::check_gl(gl, "EGL carve");
  }

  [[nodiscard]] std::string name() const override { return "egl-" + to_string(method_); }

 private:
  void build_programs() {
    const std::string common = kProjectGlsl;
    if (method_ == EglCarveMethod::kCompute) {
      const gl::Shader cs =
          gl::compile_shader(*context_, GL_COMPUTE_SHADER, common + kCompute, "carve compute");
      program_ = gl::link_program(*context_, {&cs}, "carve compute");
    } else {
      const std::string defines = method_ == EglCarveMethod::kBlend ? "#define BLEND 1\n" : "";
      const gl::Shader vs =
          gl::compile_shader(*context_, GL_VERTEX_SHADER, kSliceVertex, "carve slices (vertex)");
      const gl::Shader fs =
          gl::compile_shader(*context_, GL_FRAGMENT_SHADER, defines + common + kSliceFragment,
                             "carve slices (fragment)");
      program_ = gl::link_program(*context_, {&vs, &fs}, "carve slices");
    }
    const gl::GlFunctions& gl = context_->gl();
    const GLuint p = program_.get();
    const GLuint block = gl.GetUniformBlockIndex(p, "Cameras");
    HULLCAP_CHECK(block != GL_INVALID_INDEX, "uniform block 'Cameras' missing");
    gl.UniformBlockBinding(p, block, 0);
    gl.UseProgram(p);
    gl.Uniform1i(gl.GetUniformLocation(p, "u_masks"), 0);
    const GridSpec& g = options_.grid;
    gl.Uniform3i(gl.GetUniformLocation(p, "u_grid"), g.nx, g.ny, g.nz);
  }

  void setup_slices(int limit) {
    const GridSpec& g = options_.grid;
    // Near-square tile layout: columns ~ sqrt(nz * ny / nx), within the limit.
    const int fit_cols = std::max(1, limit / g.nx);
    const int fit_rows = std::max(1, limit / g.ny);
    int cols = static_cast<int>(std::ceil(std::sqrt(double(g.nz) * g.ny / g.nx)));
    cols = std::clamp(cols, 1, std::min(fit_cols, g.nz));
    const int rows = std::min(fit_rows, (g.nz + cols - 1) / cols);
    cols_ = cols;
    slices_per_pass_ = std::min(g.nz, cols * rows);
    fb_width_ = cols * g.nx;
    fb_height_ = ((slices_per_pass_ + cols - 1) / cols) * g.ny;
    const gl::GlFunctions& gl = context_->gl();
    target_ = gl::make_texture(*context_);
    gl.BindTexture(GL_TEXTURE_2D, target_.get());
    gl.TexStorage2D(GL_TEXTURE_2D, 1, GL_R8, fb_width_, fb_height_);
    framebuffer_ = gl::make_framebuffer(*context_);
    gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_.get());
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target_.get(), 0);
    const GLenum buffers[] = {GL_COLOR_ATTACHMENT0};
    gl.DrawBuffers(1, buffers);
    gl::check_framebuffer(*context_, "the tiled slice buffer");
    if (context_->info().gles) {
      // GLES guarantees only RGBA reads of a normalised target; R8 -> RED is
      // what every GLES 3 driver we know offers as its second format.
      GLint format = 0, type = 0;
      gl.GetIntegerv(GL_IMPLEMENTATION_COLOR_READ_FORMAT, &format);
      gl.GetIntegerv(GL_IMPLEMENTATION_COLOR_READ_TYPE, &type);
      if (format != GL_RED || type != GL_UNSIGNED_BYTE) {
        throw Error(
            "EGL carver: this GLES driver cannot read back an R8 target; use the "
            "compute method");
      }
    }
    readback_.assign(static_cast<std::size_t>(fb_width_) * static_cast<std::size_t>(fb_height_), 0);
    const GLuint p = program_.get();
    gl.UseProgram(p);
    gl.Uniform2i(gl.GetUniformLocation(p, "u_layout"), cols_, fb_height_);
    gl.Uniform2i(gl.GetUniformLocation(p, "u_fb"), fb_width_, fb_height_);
  }

  void upload_masks(const Rig& rig, const std::vector<cv::Mat>& masks) {
    const gl::GlFunctions& gl = context_->gl();
    int w = 0, h = 0;
    for (const Camera& c : rig.cameras) {
      w = std::max(w, c.width);
      h = std::max(h, c.height);
    }
    const gl::GlInfo& info = context_->info();
    if (w > info.max_texture_size || h > info.max_texture_size ||
        rig.size() > info.max_array_layers) {
      throw Error(fmt::format("EGL carver: {} masks of up to {}x{} exceed the GPU's texture limits",
                              rig.size(), w, h));
    }
    if (!masks_ || w != mask_width_ || h != mask_height_ || rig.size() != mask_layers_) {
      masks_ = gl::make_texture(*context_);
      gl.ActiveTexture(GL_TEXTURE0);
      gl.BindTexture(GL_TEXTURE_2D_ARRAY, masks_.get());
      gl.TexStorage3D(GL_TEXTURE_2D_ARRAY, 1, GL_R8UI, w, h, rig.size());
      gl.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      gl.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
      mask_width_ = w;
      mask_height_ = h;
      mask_layers_ = rig.size();
      gl::check_gl(gl, "allocating the mask textures");
    }
    gl.ActiveTexture(GL_TEXTURE0);
    gl.BindTexture(GL_TEXTURE_2D_ARRAY, masks_.get());
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (int i = 0; i < rig.size(); ++i) {
      const cv::Mat& m = masks[static_cast<std::size_t>(i)];
      gl.PixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(m.step[0]));
      gl.TexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, i, m.cols, m.rows, 1, GL_RED_INTEGER,
                       GL_UNSIGNED_BYTE, m.data);
    }
    gl.PixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  }

  void upload_cameras(const Rig& rig) {
    for (int i = 0; i < rig.size(); ++i) {
      camera_block(rig.cameras[static_cast<std::size_t>(i)], options_.grid,
                   camera_data_.data() + static_cast<std::size_t>(i * kVec4PerCamera * 4));
    }
    const gl::GlFunctions& gl = context_->gl();
    gl.BindBuffer(GL_UNIFORM_BUFFER, camera_buffer_.get());
    gl.BufferSubData(GL_UNIFORM_BUFFER, 0,
                     static_cast<GLsizeiptr>(rig.size() * kVec4PerCamera * 4 * sizeof(float)),
                     camera_data_.data());
    gl.BindBufferBase(GL_UNIFORM_BUFFER, 0, camera_buffer_.get());
    gl.UseProgram(program_.get());
    gl.Uniform1i(gl.GetUniformLocation(program_.get(), "u_cameras"), rig.size());
  }

  void carve_slices(const Rig& rig, Occupancy& out) {
    const gl::GlFunctions& gl = context_->gl();
    const GridSpec& g = options_.grid;
    const GLuint p = program_.get();
    const GLint z0_loc = gl.GetUniformLocation(p, "u_z0");
    const GLint camera_loc = gl.GetUniformLocation(p, "u_camera");
    gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_.get());
    gl.Viewport(0, 0, fb_width_, fb_height_);
    gl.BindVertexArray(vertex_array_.get());
    gl.Disable(GL_DEPTH_TEST);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    for (int z0 = 0; z0 < g.nz; z0 += slices_per_pass_) {
      const int slices = std::min(slices_per_pass_, g.nz - z0);
      gl.Uniform1i(z0_loc, z0);
      if (method_ == EglCarveMethod::kBlend) {
        // Start from "inside every silhouette"; each camera's draw keeps the
        // minimum, so a texel stays 1 only where all cameras say inside.
        const GLfloat one[] = {1.0F, 1.0F, 1.0F, 1.0F};
        gl.ClearBufferfv(GL_COLOR, 0, one);
        gl.Enable(GL_BLEND);
        gl.BlendEquation(GL_MIN);
        for (int i = 0; i < rig.size(); ++i) {
          gl.Uniform1i(camera_loc, i);
          gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, slices);
        }
        gl.Disable(GL_BLEND);
      } else {
        gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, slices);
      }
      const int rows = (slices + cols_ - 1) / cols_;
      gl.ReadPixels(0, 0, fb_width_, rows * g.ny, GL_RED, GL_UNSIGNED_BYTE, readback_.data());
      std::uint64_t* words = out.words().data();
      for (int s = 0; s < slices; ++s) {
        const int tx = s % cols_, ty = s / cols_;
        const int z = z0 + s;
        for (int y = 0; y < g.ny; ++y) {
          const std::uint8_t* row =
              readback_.data() + static_cast<std::size_t>(ty * g.ny + y) * fb_width_ + tx * g.nx;
          pack_row(row, g.nx, g.index(0, y, z), words);
        }
      }
    }
  }

  void carve_compute(const Rig& rig, Occupancy& out) {
    const gl::GlFunctions& gl = context_->gl();
    const GridSpec& g = options_.grid;
    const auto count = static_cast<std::uint64_t>(g.count());
    const std::uint64_t words32 = (count + 31) / 32;
    const std::size_t bytes = static_cast<std::size_t>(words32) * 4;
    if (!words_ || words_bytes_ != bytes) {
      words_ = gl::make_buffer(*context_);
      gl.BindBuffer(GL_SHADER_STORAGE_BUFFER, words_.get());
      gl.BufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(bytes), nullptr,
                    GL_DYNAMIC_READ);
      words_bytes_ = bytes;
      gl::check_gl(gl, "allocating the occupancy buffer");
    }
    const GLuint p = program_.get();
    gl.UseProgram(p);
    const std::uint64_t groups = (words32 + kComputeGroup - 1) / kComputeGroup;
    const auto groups_x = static_cast<GLuint>(std::min<std::uint64_t>(groups, kMaxGroupsX));
    const auto groups_y = static_cast<GLuint>((groups + groups_x - 1) / groups_x);
    gl.Uniform1ui(gl.GetUniformLocation(p, "u_words"), static_cast<GLuint>(words32));
    gl.Uniform1ui(gl.GetUniformLocation(p, "u_count"), static_cast<GLuint>(count));
    gl.Uniform1ui(gl.GetUniformLocation(p, "u_row"), groups_x * kComputeGroup);
    gl.BindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, words_.get());
    gl.DispatchCompute(groups_x, groups_y, 1);
    gl.MemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT);
    gl.BindBuffer(GL_SHADER_STORAGE_BUFFER, words_.get());
    const void* mapped = gl.MapBufferRange(GL_SHADER_STORAGE_BUFFER, 0,
                                           static_cast<GLsizeiptr>(bytes), GL_MAP_READ_BIT);
    if (mapped == nullptr) {
      gl::check_gl(gl, "mapping the occupancy buffer");
      throw Error("EGL carver: cannot map the occupancy buffer");
    }
    std::memcpy(out.words().data(), mapped, bytes);
    gl.UnmapBuffer(GL_SHADER_STORAGE_BUFFER);
    (void)rig;
  }

  CarveOptions options_;
  EglCarverOptions egl_;
  std::unique_ptr<gl::EglContext> context_;  // first: destroyed after the GL objects below
  EglCarveMethod method_ = EglCarveMethod::kAuto;
  gl::Program program_;
  gl::Buffer camera_buffer_;
  gl::VertexArray vertex_array_;
  gl::Texture masks_;
  int mask_width_ = 0;
  int mask_height_ = 0;
  int mask_layers_ = 0;
  gl::Texture target_;
  gl::Framebuffer framebuffer_;
  int cols_ = 1;
  int slices_per_pass_ = 1;
  int fb_width_ = 0;
  int fb_height_ = 0;
  std::vector<std::uint8_t> readback_;
  gl::Buffer words_;
  std::size_t words_bytes_ = 0;
  std::vector<float> camera_data_;
};

}  // namespace

void EglCarverOptions::check() const {
  context.check();
  if (max_framebuffer_size < 64 || max_framebuffer_size > 65536) {
    throw Error(
        fmt::format("EGL carver: 'max_framebuffer_size' must be in 64..65536 texels, got {}",
                    max_framebuffer_size));
  }
}

EglCarveMethod parse_egl_carve_method(const std::string& name) {
  if (name == "auto") return EglCarveMethod::kAuto;
  if (name == "blend") return EglCarveMethod::kBlend;
  if (name == "single") return EglCarveMethod::kSinglePass;
  if (name == "compute") return EglCarveMethod::kCompute;
  throw Error(fmt::format("EGL carve method '{}': expected auto, blend, single or compute", name));
}

std::string to_string(EglCarveMethod method) {
  switch (method) {
    case EglCarveMethod::kAuto:
      return "auto";
    case EglCarveMethod::kBlend:
      return "blend";
    case EglCarveMethod::kSinglePass:
      return "single";
    case EglCarveMethod::kCompute:
      return "compute";
  }
  return "?";
}

Expected<std::unique_ptr<Carver>> create_egl_carver(const CarveOptions& options) {
  return create_egl_carver(options, EglCarverOptions{});
}

Expected<std::unique_ptr<Carver>> create_egl_carver(const CarveOptions& options,
                                                    const EglCarverOptions& egl) {
  options.check();
  egl.check();
  auto context = gl::EglContext::create(egl.context);
  if (!context) {
    return Expected<std::unique_ptr<Carver>>::failure("carving backend 'egl': " + context.error());
  }
  try {
    return std::unique_ptr<Carver>(
        std::make_unique<EglCarver>(options, egl, std::move(context.value())));
  } catch (const Error& e) {
    // A driver that creates a context but cannot run our shaders (too old,
    // broken) is "EGL unavailable" for the caller, not a crash.
    return Expected<std::unique_ptr<Carver>>::failure(std::string("carving backend 'egl': ") +
                                                      e.what());
  }
}

}  // namespace hullcap
