// The GPU carver (paper section 2.2) on a headless EGL context: every
// silhouette is projected onto the grid's z-slices, tiled into one frame
// buffer, by projective texture mapping evaluated per fragment (lens
// distortion included) at the voxel centre; the intersection is taken by
// blending, in one pass over all cameras, or by a compute shader that writes
// packed occupancy words directly.
// Same answer as GoldCarver except voxels whose exact (double) projected
// centre lies within kEglCarveTolerancePx of a mask edge in some camera: GPU
// float arithmetic may round those the other way.
// Threading: the carver creates its GL context in its constructor, on the
// calling thread; carve() must run on that same thread (a ContractError
// otherwise), and so should the destructor.
#pragma once

#include "actors/carving/carver.hpp"
#include "runtime/gl/egl_context.hpp"

#include <memory>
#include <string>

namespace hullcap {

// The documented tolerance of the EGL carver against gold, in pixels: a voxel
// may differ only if, in some camera, its exact (double) projected centre lies
// within this distance of a pixel boundary across which the mask changes
// (distance_to_mask_edge in actors/carving/edge_distance.hpp). Measured on
// llvmpipe: the largest distance among differing voxels was under 1e-5 px
// (float arithmetic on 320..640 px images); 1e-3 px leaves a 100x margin for
// other GPUs' rounding and fused multiply-adds.
inline constexpr double kEglCarveTolerancePx = 1e-3;

enum class EglCarveMethod {
  kAuto,        // compute when the context has it, else single-pass slices
  kBlend,       // the paper: one draw of all tiles per camera, GL_MIN blending
  kSinglePass,  // one draw of all tiles, every camera tested in the fragment shader
  kCompute,     // compute shader, one invocation per 32-voxel word (GL 4.3 / GLES 3.1)
};

struct EglCarverOptions {
  EglCarveMethod method = EglCarveMethod::kAuto;
  gl::EglContextOptions context;  // which EGL platform / device / GL API
  int max_framebuffer_size =
      4096;  // texels per side of the tiled slice buffer (more slices -> passes)
  // Throws hullcap::Error naming the field when invalid.
  void check() const;
};

EglCarveMethod parse_egl_carve_method(const std::string& name);  // auto|blend|single|compute
std::string to_string(EglCarveMethod method);

// The kEgl backend of Carver::create: an error message (never a throw or a
// crash) when EGL or a usable GL context is unavailable.
Expected<std::unique_ptr<Carver>> create_egl_carver(const CarveOptions& options);
Expected<std::unique_ptr<Carver>> create_egl_carver(const CarveOptions& options,
                                                    const EglCarverOptions& egl);

}  // namespace hullcap
